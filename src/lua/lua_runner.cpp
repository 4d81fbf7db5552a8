// Lua states for scripts: the libraries a script gets (all of Lua's, or the sandbox's), loading text
// chunks only, running a script and converting its result.
//
// Binary chunks are refused everywhere: precompiled bytecode is not verified by Lua, and an altered one
// reads and writes memory at will. The standard load, loadfile, dofile and the package searcher for
// Lua files are replaced by versions that load text only; the originals are not kept anywhere a script
// could reach (an upvalue would be, through debug.getupvalue).
#include <cctype>
#include <cstring>
#include <fstream>

#include "levelmorph/error.h"
#include "levelmorph/lua.h"
#include "lua_support.h"

namespace lm::lua {

using namespace detail;

namespace {

// ---------- text-only loading (plain C: errors longjmp through these frames, which own nothing) ----------

constexpr int kReaderSlot = 5;  // where load's reader keeps the piece it returned (lbaselib does the same)

const char* readPiece(lua_State* L, void*, size_t* size) {
  luaL_checkstack(L, 2, "too many nested functions");
  lua_pushvalue(L, 1);
  lua_call(L, 0, 1);
  if (lua_isnil(L, -1)) {
    lua_pop(L, 1);
    *size = 0;
    return nullptr;
  }
  if (!lua_isstring(L, -1)) luaL_error(L, "reader function must return a string");
  lua_replace(L, kReaderSlot);
  return lua_tolstring(L, kReaderSlot, size);
}

// The result protocol of load and loadfile: the function (with `env` as its first upvalue when given),
// or nil and the message.
int loaded(lua_State* L, int status, int env) {
  if (status != LUA_OK) {
    lua_pushnil(L);
    lua_insert(L, -2);
    return 2;
  }
  if (env != 0) {
    lua_pushvalue(L, env);
    if (!lua_setupvalue(L, -2, 1)) lua_pop(L, 1);
  }
  return 1;
}

// A mode without 't' asks for binary chunks only: refused with load's own kind of answer.
bool textAllowed(lua_State* L, int modeArg) {
  const char* mode = luaL_optstring(L, modeArg, "bt");
  return std::strchr(mode, 't') != nullptr;
}

int refuseBinary(lua_State* L) {
  lua_pushnil(L);
  lua_pushstring(L, "binary chunks are not loaded (levelmorph loads text chunks only)");
  return 2;
}

// load(chunk [, chunkname [, mode [, env]]]) with mode "t" whatever is asked.
int l_load(lua_State* L) {
  size_t len = 0;
  const char* s = lua_tolstring(L, 1, &len);
  const int env = !lua_isnone(L, 4) ? 4 : 0;
  if (!textAllowed(L, 3)) return refuseBinary(L);
  int status;
  if (s) {
    const char* name = luaL_optstring(L, 2, s);
    status = luaL_loadbufferx(L, s, len, name, "t");
  } else {
    const char* name = luaL_optstring(L, 2, "=(load)");
    luaL_checktype(L, 1, LUA_TFUNCTION);
    lua_settop(L, kReaderSlot);
    status = lua_load(L, readPiece, nullptr, name, "t");
  }
  return loaded(L, status, env);
}

// loadfile([filename [, mode [, env]]]) with mode "t".
int l_loadfile(lua_State* L) {
  const char* name = luaL_optstring(L, 1, nullptr);
  const int env = !lua_isnone(L, 3) ? 3 : 0;
  if (!textAllowed(L, 2)) return refuseBinary(L);
  return loaded(L, luaL_loadfilex(L, name, "t"), env);
}

// dofile([filename]) with mode "t".
int l_dofile(lua_State* L) {
  const char* name = luaL_optstring(L, 1, nullptr);
  lua_settop(L, 1);
  if (luaL_loadfilex(L, name, "t") != LUA_OK) return lua_error(L);
  lua_call(L, 0, LUA_MULTRET);
  return lua_gettop(L) - 1;
}

// package.searchers[2]: a Lua module from package.path, as text.
int l_searchText(lua_State* L) {
  const char* name = luaL_checkstring(L, 1);
  lua_getfield(L, LUA_REGISTRYINDEX, LUA_LOADED_TABLE);
  lua_getfield(L, -1, LUA_LOADLIBNAME);
  if (!lua_istable(L, -1)) return luaL_error(L, "'package' is not a table");
  lua_getfield(L, -1, "searchpath");
  lua_pushvalue(L, 1);
  lua_getfield(L, -3, "path");
  lua_call(L, 2, 2);
  if (lua_isnil(L, -2)) return 1;  // the message of where it looked
  lua_pop(L, 1);
  const char* file = lua_tostring(L, -1);
  if (luaL_loadfilex(L, file, "t") != LUA_OK)
    return luaL_error(L, "error loading module '%s' from file '%s':\n\t%s", name, file, lua_tostring(L, -1));
  lua_pushstring(L, file);
  return 2;
}

// The sandbox's require: only modules already loaded (levelmorph and the opened libraries).
int l_requireLoaded(lua_State* L) {
  const char* name = luaL_checkstring(L, 1);
  lua_getfield(L, LUA_REGISTRYINDEX, LUA_LOADED_TABLE);
  if (lua_getfield(L, -1, name) == LUA_TNIL)
    return luaL_error(
        L, "module '%s' is not available in the sandbox (require gives levelmorph and the opened libraries)", name);
  return 1;
}

// debug.setmetatable, except on a full userdata: a file handle with a Solid's metatable (or the
// reverse) is read by the other type's functions as their own memory -- Lua's io library trusts the
// metatable too (luaL_checkudata). Everything else it does as Lua's does.
int l_debugSetmetatable(lua_State* L) {
  const int t = lua_type(L, 2);
  luaL_argexpected(L, t == LUA_TNIL || t == LUA_TTABLE, 2, "nil or table");
  if (lua_type(L, 1) == LUA_TUSERDATA)
    return luaL_error(L, "debug.setmetatable: a userdata keeps its metatable (its type) in levelmorph");
  lua_settop(L, 2);
  lua_setmetatable(L, 1);
  return 1;
}

// ---------- the libraries ----------

void openLibraries(lua_State* L, bool sandbox) {
  if (sandbox) {
    // Base, string, table, math and utf8 only: no io, os, debug, package (native modules). The base
    // library's loadfile and dofile read files, so they go too.
    const luaL_Reg libs[] = {{LUA_GNAME, luaopen_base},       {LUA_STRLIBNAME, luaopen_string},
                             {LUA_TABLIBNAME, luaopen_table}, {LUA_MATHLIBNAME, luaopen_math},
                             {LUA_UTF8LIBNAME, luaopen_utf8}, {nullptr, nullptr}};
    for (const luaL_Reg* l = libs; l->name; ++l) {
      luaL_requiref(L, l->name, l->func, 1);
      lua_pop(L, 1);
    }
    lua_pushnil(L);
    lua_setglobal(L, "loadfile");
    lua_pushnil(L);
    lua_setglobal(L, "dofile");
    lua_pushcfunction(L, l_requireLoaded);
    lua_setglobal(L, "require");
  } else {
    luaL_openlibs(L);
    lua_pushcfunction(L, l_loadfile);
    lua_setglobal(L, "loadfile");
    lua_pushcfunction(L, l_dofile);
    lua_setglobal(L, "dofile");
    lua_getglobal(L, LUA_LOADLIBNAME);
    lua_getfield(L, -1, "searchers");
    lua_pushcfunction(L, l_searchText);
    lua_rawseti(L, -2, 2);
    lua_pop(L, 2);
    lua_getglobal(L, LUA_DBLIBNAME);
    lua_pushcfunction(L, l_debugSetmetatable);
    lua_setfield(L, -2, "setmetatable");
    lua_pop(L, 1);
  }
  lua_pushcfunction(L, l_load);
  lua_setglobal(L, "load");
}

// Runs inside lua_pcall: the libraries, the lm table, package.loaded.levelmorph.
int openAll(lua_State* L) {
  const bool sandbox = lua_toboolean(L, 1);
  openLibraries(L, sandbox);
  openModule(L, sandbox);
  lua_pushvalue(L, -1);
  lua_setglobal(L, "lm");
  luaL_getsubtable(L, LUA_REGISTRYINDEX, LUA_LOADED_TABLE);
  lua_pushvalue(L, -2);
  lua_setfield(L, -2, "levelmorph");
  lua_pop(L, 2);
  return 0;
}

// ---------- running ----------

constexpr int kHookEvery = 1000;  // instructions between checks of the limit

void countInstructions(lua_State* L, lua_Debug*) {
  StateInfo& s = stateInfo(L);
  if (s.limit > 0 && (s.used += kHookEvery) > s.limit) luaL_error(L, "instruction limit reached (%lld)", s.limit);
  if (pastTimeLimit(s)) {
    // luaL_error longjmps out of this frame: nothing here may own memory (a std::string would leak).
    char msg[64];
    timeLimitMessage(s, msg, sizeof msg);
    luaL_error(L, "%s", msg);
  }
}

// A Lua state and what it carries, closed together.
struct State {
  StateInfo info;
  lua_State* L = nullptr;
  explicit State(const RunOptions& opt) {
    L = luaL_newstate();
    if (!L) throw Error("lua", "cannot create a Lua state (out of memory)");
    info.main = L;
    info.limit = opt.instructionLimit;
    info.timeLimit = opt.timeLimit;
    info.memoryLimit = opt.memoryLimit;
    info.start = std::chrono::steady_clock::now();
    *static_cast<StateInfo**>(lua_getextraspace(L)) = &info;
    if (opt.instructionLimit > 0 || opt.timeLimit > 0) lua_sethook(L, countInstructions, LUA_MASKCOUNT, kHookEvery);
    lua_pushcfunction(L, openAll);
    lua_pushboolean(L, opt.sandbox);
    if (lua_pcall(L, 1, 0, 0) != LUA_OK) {
      lua_close(L);
      throw Error("lua", "cannot open the Lua libraries");
    }
  }
  ~State() { lua_close(L); }
  State(const State&) = delete;
  State& operator=(const State&) = delete;
};

// "file:12: message" -> Error("file:12", "message"); other messages keep `fallback` as the source.
Error scriptError(const std::string& msg, const std::string& fallback) {
  for (size_t p = msg.find(':'); p != std::string::npos; p = msg.find(':', p + 1)) {
    size_t q = p + 1;
    while (q < msg.size() && std::isdigit(static_cast<unsigned char>(msg[q]))) ++q;
    if (q > p + 1 && q + 1 < msg.size() && msg[q] == ':' && msg[q + 1] == ' ')
      return Error(msg.substr(0, q), msg.substr(q + 2));
  }
  return Error(fallback, msg);
}

// The script's result converted after it returned: a large one (a 3 000-frame morph's records) took 5 s
// in the fuzzer's build, so the time limit holds for each table here too. (Thrown between Lua API calls,
// on no Lua frame.)
nlohmann::json toJson(lua_State* L, int i, int depth) {
  i = lua_absindex(L, i);
  switch (lua_type(L, i)) {
    case LUA_TNIL:
    case LUA_TNONE:
      return nullptr;
    case LUA_TBOOLEAN:
      return bool(lua_toboolean(L, i));
    case LUA_TNUMBER:
      if (lua_isinteger(L, i)) return int64_t(lua_tointeger(L, i));
      if (std::isfinite(lua_tonumber(L, i))) return double(lua_tonumber(L, i));
      return nullptr;
    case LUA_TSTRING: {
      size_t n = 0;
      const char* s = lua_tolstring(L, i, &n);
      return std::string(s, n);
    }
    case LUA_TTABLE: {
      if (pastTimeLimit(stateInfo(L))) {
        char msg[64];
        timeLimitMessage(stateInfo(L), msg, sizeof msg);
        throw Error("lua", msg);
      }
      if (depth > 32) return "table";
      const lua_Unsigned n = lua_rawlen(L, i);
      size_t keys = 0;
      lua_pushnil(L);
      while (lua_next(L, i) != 0) {
        ++keys;
        lua_pop(L, 1);
      }
      if (n > 0 && keys == n) {
        nlohmann::json a = nlohmann::json::array();
        for (lua_Unsigned k = 1; k <= n; ++k) {
          lua_rawgeti(L, i, lua_Integer(k));
          a.push_back(toJson(L, -1, depth + 1));
          lua_pop(L, 1);
        }
        return a;
      }
      nlohmann::json o = nlohmann::json::object();
      lua_pushnil(L);
      while (lua_next(L, i) != 0) {
        std::string key;
        if (lua_type(L, -2) == LUA_TSTRING)
          key = lua_tostring(L, -2);
        else if (lua_type(L, -2) == LUA_TNUMBER) {
          lua_pushvalue(L, -2);  // convert a copy: lua_next needs the key unchanged
          key = lua_tostring(L, -1);
          lua_pop(L, 1);
        } else
          key = typeName(L, -2);
        o[key] = toJson(L, -1, depth + 1);
        lua_pop(L, 1);
      }
      return o;
    }
    default:
      return userdataText(L, i);
  }
}

nlohmann::json runLoaded(lua_State* L, int status, const std::string& display, const std::vector<std::string>& args) {
  if (status != LUA_OK) {
    const std::string msg = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : "cannot load the script";
    if (status == LUA_ERRFILE) throw Error(display, "cannot read the script");
    throw scriptError(msg, display);
  }
  // arg[0] = script, arg[1..n] = args (as the lua interpreter does); the chunk also gets them as ...
  lua_createtable(L, int(args.size()), 1);
  lua_pushlstring(L, display.data(), display.size());
  lua_rawseti(L, -2, 0);
  for (size_t i = 0; i < args.size(); ++i) {
    lua_pushlstring(L, args[i].data(), args[i].size());
    lua_rawseti(L, -2, lua_Integer(i + 1));
  }
  lua_setglobal(L, "arg");
  for (const auto& a : args) lua_pushlstring(L, a.data(), a.size());
  if (lua_pcall(L, int(args.size()), 1, 0) != LUA_OK) {
    std::string msg;
    if (lua_type(L, -1) == LUA_TSTRING || lua_type(L, -1) == LUA_TNUMBER)
      msg = lua_tostring(L, -1);
    else
      msg = "error object is a " + typeName(L, -1) + " value";
    throw scriptError(msg, display);
  }
  return toJson(L, -1, 0);
}

}  // namespace

nlohmann::json runFile(const std::string& path, const std::vector<std::string>& args, const RunOptions& opt) {
  {
    std::ifstream probe(path);
    if (!probe) throw Error(path, "cannot read the script");
  }
  State g(opt);
  const int status = luaL_loadfilex(g.L, path.c_str(), "t");
  return runLoaded(g.L, status, path, args);
}

nlohmann::json runString(const std::string& code, const std::string& chunkName, const std::vector<std::string>& args,
                         const RunOptions& opt) {
  State g(opt);
  const std::string name = "=" + chunkName;
  const int status = luaL_loadbufferx(g.L, code.data(), code.size(), name.c_str(), "t");
  return runLoaded(g.L, status, chunkName, args);
}

}  // namespace lm::lua
