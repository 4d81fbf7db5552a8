// Private to the Lua bindings: the userdata types and their tags, argument checks that throw C++
// exceptions, the guard that turns exceptions into Lua errors, and helpers that push results.
//
// Rule that keeps scripts from crashing the program: no Lua error may unwind (longjmp) through a C++
// frame that owns objects, and no C++ exception may cross a Lua C frame. So every function registered
// with Lua is wrapped by guarded<>: the body checks its arguments with helpers that throw C++ exceptions
// (never luaL_check*), calls the library inside try, and only after every C++ object is gone raises the
// Lua error with the script position (luaL_where) in front of the message.
//
// A userdata is recognised by a tag in its own memory, never by its metatable: a script with the debug
// library can put any metatable on any userdata (debug.setmetatable) and reach __gc past the
// __metatable guard (debug.getmetatable), so
//   - testUd<T> checks the block's size and its tag (the address of a per-type constant), so a Solid's
//     metatable on a Grid, a file handle or a finalised object is never read as a Solid;
//   - a finaliser destroys the value once and marks the block dead; calling __gc again does nothing,
//     and any later use of the object is an argument error ("Solid expected, got a finalised Solid").
#pragma once
#include <atomic>
#include <chrono>
#include <cstdio>
#include <lua.hpp>
#include <memory>
#include <mutex>
#include <new>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "levelmorph/api.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluate.h"
#include "levelmorph/sdf_grid.h"
#include "levelmorph/solid.h"
#include "levelmorph/trimesh.h"

namespace lm::lua::detail {

// ---------- userdata types ----------

// A Lua function held for an Objective: its own coroutine thread (so it can be called from C++ at any
// time), registry references that keep both alive, and a lock (the optimiser may evaluate from threads).
struct LuaFunction {
  lua_State* main = nullptr;    // the state's main thread: checks that the registry still holds `thread`
  lua_State* thread = nullptr;  // null once the Objective was collected or the state closed
  int fnRef = LUA_NOREF, threadRef = LUA_NOREF;
  std::recursive_mutex mutex;     // recursive: the finaliser may run inside a call, on the calling thread
  int active = 0;                 // calls running (under mutex)
  std::atomic<bool> dead{false};  // finalised while a call was running
};

struct Objective {
  std::shared_ptr<Evaluator> evaluator;
  std::shared_ptr<LuaFunction> fn;  // for objectives backed by a Lua function
};

using MeshPtr = std::shared_ptr<TriMesh>;

template <class T>
struct Type;
template <>
struct Type<Solid> {
  static constexpr const char* meta = "lm.Solid";
  static constexpr const char* name = "Solid";
  static constexpr char tag = 0;  // its address is the tag
};
template <>
struct Type<SdfGrid> {
  static constexpr const char* meta = "lm.Grid";
  static constexpr const char* name = "Grid";
  static constexpr char tag = 0;
};
template <>
struct Type<MeshPtr> {
  static constexpr const char* meta = "lm.Mesh";
  static constexpr const char* name = "Mesh";
  static constexpr char tag = 0;
};
template <>
struct Type<Objective> {
  static constexpr const char* meta = "lm.Objective";
  static constexpr const char* name = "Objective";
  static constexpr char tag = 0;
};

// The memory of one of our userdata.
template <class T>
struct Box {
  const void* tag;
  bool alive;
  T value;
};

// Our block of type T at index i (alive or finalised), or null.
template <class T>
Box<T>* boxAt(lua_State* L, int i) {
  if (lua_type(L, i) != LUA_TUSERDATA || lua_rawlen(L, i) != sizeof(Box<T>)) return nullptr;
  auto* b = static_cast<Box<T>*>(lua_touserdata(L, i));
  return b->tag == &Type<T>::tag ? b : nullptr;
}

// The live value of type T at index i, or null.
template <class T>
T* testUd(lua_State* L, int i) {
  Box<T>* b = boxAt<T>(L, i);
  return b && b->alive ? &b->value : nullptr;
}

// __gc of every type: idempotent, and a no-op on anything that is not a live T.
template <class T>
void finalise(lua_State* L, int i) {
  if (Box<T>* b = boxAt<T>(L, i); b && b->alive) {
    b->alive = false;
    b->value.~T();
  }
}

// Type name for messages: "Solid", "Grid", ... for ours ("finalised Solid" after __gc), Lua's otherwise.
std::string typeName(lua_State* L, int i);

// ---------- argument checks that throw C++ exceptions ----------

struct ArgError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Args {
  lua_State* L;
  const char* fn;
  int self = 0;  // 1 for methods: argument numbers in messages count after self

  [[noreturn]] void fail(int i, const std::string& expected) const;
  bool none(int i) const { return lua_isnoneornil(L, i); }
  double num(int i) const;
  double optNum(int i, double def) const { return none(i) ? def : num(i); }
  std::string str(int i) const;
  template <class T>
  T& ud(int i) const {
    T* p = testUd<T>(L, i);
    if (!p) fail(i, Type<T>::name);
    return *p;
  }
  Vec3 vec(int i) const { return {num(i), num(i + 1), num(i + 2)}; }
  // A Solid, a Mesh (as a mesh solid) or a string (primitive spec or mesh file).
  Solid solid(int i) const;
  api::Options options(int i, std::string_view op) const;
  // A name or a list of names.
  std::vector<std::string> names(int i) const;
};

// Pushes a new object. The metatable comes from the registry, which a script with the debug library
// can change: lua_setmetatable with a non-table is undefined, so that is an error.
template <class T>
void pushUd(lua_State* L, T value) {
  if (luaL_getmetatable(L, Type<T>::meta) != LUA_TTABLE) {
    lua_pop(L, 1);
    throw ArgError(std::string("the registry's '") + Type<T>::meta + "' is no metatable: a script replaced it");
  }
  void* p = lua_newuserdatauv(L, sizeof(Box<T>), 0);
  new (p) Box<T>{&Type<T>::tag, true, std::move(value)};
  lua_pushvalue(L, -2);
  lua_setmetatable(L, -2);
  lua_remove(L, -2);
}

// ---------- the guard ----------

using Fn = int (*)(lua_State*);

// Raises the Lua error "<script position>: msg" (does not return); call it with no C++ object alive.
int raiseError(lua_State* L, const char* msg);

template <Fn F>
int guarded(lua_State* L) {
  char msg[2048];
  try {
    return F(L);
  } catch (const std::bad_alloc&) {
    std::snprintf(msg, sizeof msg, "out of memory; use a coarser res or voxel");
  } catch (const Error& e) {
    // The one place Lua spells the core's fields: as a script sets them, "res =".
    std::snprintf(msg, sizeof msg, "%s", api::scriptMessage(e, " =").c_str());
  } catch (const std::exception& e) {
    std::snprintf(msg, sizeof msg, "%s", e.what());
  } catch (...) {
    std::snprintf(msg, sizeof msg, "unknown error");
  }
  return raiseError(L, msg);
}

// ---------- pushing results ----------

void pushVec(lua_State* L, const Vec3& v);
int pushBounds(lua_State* L, const BBox& b);
void setField(lua_State* L, const char* name, double v, api::FieldType t);
void setString(lua_State* L, const char* name, const std::string& s);

// ---------- between the bindings and the runner ----------

// Per state, in the memory of a pointer every thread of the state carries (lua_getextraspace; threads
// copy their creator's), out of any script's reach -- the registry is not (debug.getregistry).
struct StateInfo {
  lua_State* main = nullptr;
  long long limit = 0, used = 0;  // instruction limit (0: none) and instructions counted
  double timeLimit = 0;           // seconds (0: none), from `start`
  std::chrono::steady_clock::time_point start{};
  double memoryLimit = 0;  // bytes per grid (0: the machine's)
};
inline StateInfo& stateInfo(lua_State* L) { return **static_cast<StateInfo**>(lua_getextraspace(L)); }
// Whether the script has a time limit and has run past it; the message then, into a caller's buffer (the
// instruction hook raises it with luaL_error, whose longjmp must leave no heap memory behind).
bool pastTimeLimit(const StateInfo& s);
void timeLimitMessage(const StateInfo& s, char* out, size_t size);
// A progress callback for the lm operations that throws (std::runtime_error, the message alone) once the
// script's time is up (empty when it has no time limit), and the lattice options with the script's memory
// limit.
ProgressFn timeLimitCheck(lua_State* L);
LatticeOptions withMemoryLimit(lua_State* L, LatticeOptions lattice);

// Registers the types' metatables and pushes the module table (without the operations a sandboxed
// script may not use: lm.command runs shell commands).
void openModule(lua_State* L, bool sandbox);
// What toJson gives for one of our userdata (a Solid's description, a Mesh's size), or its type name.
std::string userdataText(lua_State* L, int i);

}  // namespace lm::lua::detail
