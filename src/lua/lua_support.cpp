// The non-template parts of lua_support.h: messages, argument conversion, pushing results.
#include "lua_support.h"

#include <cmath>

#include "levelmorph/error.h"

namespace lm::lua::detail {

namespace {

template <class T>
bool named(lua_State* L, int i, std::string& out) {
  Box<T>* b = boxAt<T>(L, i);
  if (!b) return false;
  out = b->alive ? Type<T>::name : std::string("finalised ") + Type<T>::name;
  return true;
}

}  // namespace

std::string typeName(lua_State* L, int i) {
  std::string n;
  if (named<Solid>(L, i, n) || named<SdfGrid>(L, i, n) || named<MeshPtr>(L, i, n) || named<Objective>(L, i, n))
    return n;
  return luaL_typename(L, i);
}

void timeLimitMessage(const StateInfo& s, char* out, size_t size) {
  std::snprintf(out, size, "time limit reached (%g s)", s.timeLimit);
}

bool pastTimeLimit(const StateInfo& s) {
  return s.timeLimit > 0 &&
         std::chrono::duration<double>(std::chrono::steady_clock::now() - s.start).count() > s.timeLimit;
}

ProgressFn timeLimitCheck(lua_State* L) {
  const StateInfo* s = &stateInfo(L);  // lives as long as the state, so as long as any call in it
  if (!(s->timeLimit > 0)) return {};
  // Called from the operation's own thread between its parallel loops (rasterise, morph): throwing
  // there unwinds through plain C++ frames to guarded<>, which makes it the script's Lua error.
  return [s](std::string_view, double) {
    if (!pastTimeLimit(*s)) return;
    char msg[64];
    timeLimitMessage(*s, msg, sizeof msg);
    throw std::runtime_error(msg);
  };
}

LatticeOptions withMemoryLimit(lua_State* L, LatticeOptions lattice) {
  lattice.memoryLimit = stateInfo(L).memoryLimit;
  return lattice;
}

int raiseError(lua_State* L, const char* msg) {
  luaL_where(L, 1);
  lua_pushstring(L, msg);
  lua_concat(L, 2);
  return lua_error(L);
}

void Args::fail(int i, const std::string& expected) const {
  if (self && i == 1)
    throw ArgError("calling '" + std::string(fn) + "' on bad self (" + expected + " expected, got " + typeName(L, i) +
                   ")");
  throw ArgError("bad argument #" + std::to_string(i - self) + " to '" + fn + "' (" + expected + " expected, got " +
                 typeName(L, i) + ")");
}

double Args::num(int i) const {
  int ok = 0;
  const lua_Number v = lua_tonumberx(L, i, &ok);
  if (!ok || lua_type(L, i) != LUA_TNUMBER) fail(i, "number");
  return v;
}

std::string Args::str(int i) const {
  if (lua_type(L, i) != LUA_TSTRING) fail(i, "string");
  size_t n = 0;
  const char* s = lua_tolstring(L, i, &n);
  return {s, n};
}

Solid Args::solid(int i) const {
  if (Solid* s = testUd<Solid>(L, i)) return *s;
  if (MeshPtr* m = testUd<MeshPtr>(L, i)) return Solid::mesh(**m, "mesh");
  if (lua_type(L, i) == LUA_TSTRING) return api::loadSolid(str(i));
  fail(i, "Solid, Mesh or spec string");
}

std::vector<std::string> Args::names(int i) const {
  std::vector<std::string> out;
  if (lua_type(L, i) == LUA_TSTRING) {
    out.push_back(str(i));
    return out;
  }
  if (!lua_istable(L, i)) fail(i, "name or list of names");
  const lua_Unsigned n = lua_rawlen(L, i);
  for (lua_Unsigned k = 1; k <= n; ++k) {
    const int t = lua_rawgeti(L, i, lua_Integer(k));
    std::string v = t == LUA_TSTRING ? lua_tostring(L, -1) : "";
    lua_pop(L, 1);
    if (t != LUA_TSTRING) throw ArgError(std::string(fn) + ": names must be strings");
    out.push_back(v);
  }
  return out;
}

api::Options Args::options(int i, std::string_view op) const {
  api::Options opts;
  if (none(i)) return opts;
  if (!lua_istable(L, i)) fail(i, "option table");
  const int t = lua_absindex(L, i);
  lua_pushnil(L);
  while (lua_next(L, t) != 0) {
    if (lua_type(L, -2) != LUA_TSTRING)
      throw ArgError(std::string(op) + ": option names must be strings (got a " + typeName(L, -2) + " key)");
    const std::string key = lua_tostring(L, -2);
    switch (lua_type(L, -1)) {
      case LUA_TNUMBER:
        opts[key] = double(lua_tonumber(L, -1));
        break;
      case LUA_TBOOLEAN:
        opts[key] = bool(lua_toboolean(L, -1));
        break;
      case LUA_TSTRING:
        opts[key] = std::string(lua_tostring(L, -1));
        break;
      case LUA_TTABLE: {
        std::vector<double> v;
        const lua_Unsigned n = lua_rawlen(L, -1);
        for (lua_Unsigned k = 1; k <= n; ++k) {
          const int ty = lua_rawgeti(L, -1, lua_Integer(k));
          const double d = lua_tonumber(L, -1);
          lua_pop(L, 1);
          if (ty != LUA_TNUMBER) throw ArgError(std::string(op) + ": option '" + key + "' must be a list of numbers");
          v.push_back(d);
        }
        opts[key] = std::move(v);
        break;
      }
      default:
        if (Solid* s = testUd<Solid>(L, -1)) {
          opts[key] = *s;
          break;
        }
        throw ArgError(std::string(op) + ": option '" + key + "' cannot be a " + typeName(L, -1));
    }
    lua_pop(L, 1);
  }
  api::checkOptions(op, opts);
  return opts;
}

void pushVec(lua_State* L, const Vec3& v) {
  lua_createtable(L, 3, 0);
  lua_pushnumber(L, v.x);
  lua_rawseti(L, -2, 1);
  lua_pushnumber(L, v.y);
  lua_rawseti(L, -2, 2);
  lua_pushnumber(L, v.z);
  lua_rawseti(L, -2, 3);
}

int pushBounds(lua_State* L, const BBox& b) {
  pushVec(L, b.lo);
  pushVec(L, b.hi);
  return 2;
}

void setField(lua_State* L, const char* name, double v, api::FieldType t) {
  switch (t) {
    case api::FieldType::Integer:
      lua_pushinteger(L, lua_Integer(v));
      break;
    case api::FieldType::Boolean:
      lua_pushboolean(L, v != 0);
      break;
    default:
      lua_pushnumber(L, v);
      break;
  }
  lua_setfield(L, -2, name);
}

void setString(lua_State* L, const char* name, const std::string& s) {
  lua_pushlstring(L, s.data(), s.size());
  lua_setfield(L, -2, name);
}

std::string userdataText(lua_State* L, int i) {
  if (Solid* s = testUd<Solid>(L, i)) return s->describe();
  if (MeshPtr* m = testUd<MeshPtr>(L, i)) return "Mesh(" + std::to_string((*m)->triangleCount()) + " triangles)";
  return typeName(L, i);
}

}  // namespace lm::lua::detail
