// Lua 5.4 bindings over the plain C API (sol2 is not packaged in Debian 12).
//
// Rule that keeps scripts from crashing the program: no Lua error may unwind (longjmp) through a C++
// frame that owns objects, and no C++ exception may cross a Lua C frame. So every function registered
// with Lua is wrapped by guarded<>: the body checks its arguments with helpers that throw C++ exceptions
// (never luaL_check*), calls the library inside try, and only after every C++ object is gone raises the
// Lua error with the script position (luaL_where) in front of the message.
#include <lua.hpp>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <new>
#include <sstream>
#include <stdexcept>

#include "levelmorph/api.h"
#include "levelmorph/error.h"
#include "levelmorph/lua.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/reinitialise.h"

namespace lm::lua {

namespace {

// ---------- userdata types ----------

// A Lua function held for an Objective: its own coroutine thread (so it can be called from C++ at any
// time), registry references that keep both alive, and a lock (the optimiser may evaluate from threads).
struct LuaFunction {
  lua_State* thread = nullptr;  // null once the Objective was collected or the state closed
  int fnRef = LUA_NOREF, threadRef = LUA_NOREF;
  std::mutex mutex;
};

struct Objective {
  std::shared_ptr<Evaluator> evaluator;
  std::shared_ptr<LuaFunction> fn;  // for objectives backed by a Lua function
};

using MeshPtr = std::shared_ptr<TriMesh>;

template <class T> struct Type;
template <> struct Type<Solid> { static constexpr const char* meta = "lm.Solid"; static constexpr const char* name = "Solid"; };
template <> struct Type<SdfGrid> { static constexpr const char* meta = "lm.Grid"; static constexpr const char* name = "Grid"; };
template <> struct Type<MeshPtr> { static constexpr const char* meta = "lm.Mesh"; static constexpr const char* name = "Mesh"; };
template <> struct Type<Objective> { static constexpr const char* meta = "lm.Objective"; static constexpr const char* name = "Objective"; };

template <class T> void pushUd(lua_State* L, T value) {
  void* p = lua_newuserdatauv(L, sizeof(T), 0);
  new (p) T(std::move(value));
  luaL_setmetatable(L, Type<T>::meta);
}

template <class T> T* testUd(lua_State* L, int i) {
  return static_cast<T*>(luaL_testudata(L, lua_absindex(L, i), Type<T>::meta));
}

// Type name for messages: "Solid", "Grid", ... for ours, Lua's names otherwise.
std::string typeName(lua_State* L, int i) {
  if (testUd<Solid>(L, i)) return "Solid";
  if (testUd<SdfGrid>(L, i)) return "Grid";
  if (testUd<MeshPtr>(L, i)) return "Mesh";
  if (testUd<Objective>(L, i)) return "Objective";
  return luaL_typename(L, i);
}

// ---------- argument checks that throw C++ exceptions ----------

struct ArgError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Args {
  lua_State* L;
  const char* fn;
  int self = 0;  // 1 for methods: argument numbers in messages count after self

  [[noreturn]] void fail(int i, const std::string& expected) const {
    if (self && i == 1)
      throw ArgError("calling '" + std::string(fn) + "' on bad self (" + expected + " expected, got " + typeName(L, i) + ")");
    throw ArgError("bad argument #" + std::to_string(i - self) + " to '" + fn + "' (" + expected + " expected, got " +
                   typeName(L, i) + ")");
  }
  bool none(int i) const { return lua_isnoneornil(L, i); }
  double num(int i) const {
    int ok = 0;
    const lua_Number v = lua_tonumberx(L, i, &ok);
    if (!ok || lua_type(L, i) != LUA_TNUMBER) fail(i, "number");
    return v;
  }
  double optNum(int i, double def) const { return none(i) ? def : num(i); }
  std::string str(int i) const {
    if (lua_type(L, i) != LUA_TSTRING) fail(i, "string");
    size_t n = 0;
    const char* s = lua_tolstring(L, i, &n);
    return {s, n};
  }
  template <class T> T& ud(int i) const {
    T* p = testUd<T>(L, i);
    if (!p) fail(i, Type<T>::name);
    return *p;
  }
  Vec3 vec(int i) const { return {num(i), num(i + 1), num(i + 2)}; }
  // A Solid, a Mesh (as a mesh solid) or a string (primitive spec or mesh file).
  Solid solid(int i) const {
    if (Solid* s = testUd<Solid>(L, i)) return *s;
    if (MeshPtr* m = testUd<MeshPtr>(L, i)) return Solid::mesh(**m, "mesh");
    if (lua_type(L, i) == LUA_TSTRING) return api::loadSolid(str(i));
    fail(i, "Solid, Mesh or spec string");
  }
  api::Options options(int i, std::string_view op) const;
  // A name or a list of names.
  std::vector<std::string> names(int i) const {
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
};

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
      case LUA_TNUMBER: opts[key] = double(lua_tonumber(L, -1)); break;
      case LUA_TBOOLEAN: opts[key] = bool(lua_toboolean(L, -1)); break;
      case LUA_TSTRING: opts[key] = std::string(lua_tostring(L, -1)); break;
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

// ---------- the guard ----------

using Fn = int (*)(lua_State*);

template <Fn F> int guarded(lua_State* L) {
  char msg[2048];
  try {
    return F(L);
  } catch (const std::bad_alloc&) {
    std::snprintf(msg, sizeof msg, "out of memory; use a coarser res or voxel");
  } catch (const std::exception& e) {
    std::snprintf(msg, sizeof msg, "%s", e.what());
  } catch (...) {
    std::snprintf(msg, sizeof msg, "unknown error");
  }
  luaL_where(L, 1);
  lua_pushstring(L, msg);
  lua_concat(L, 2);
  return lua_error(L);
}

// ---------- pushing results ----------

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
    case api::FieldType::Integer: lua_pushinteger(L, lua_Integer(v)); break;
    case api::FieldType::Boolean: lua_pushboolean(L, v != 0); break;
    default: lua_pushnumber(L, v); break;
  }
  lua_setfield(L, -2, name);
}

void setString(lua_State* L, const char* name, const std::string& s) {
  lua_pushlstring(L, s.data(), s.size());
  lua_setfield(L, -2, name);
}

// ---------- solids ----------

int l_sphere(lua_State* L) { Args a{L, "sphere"}; pushUd(L, Solid::sphere(a.num(1))); return 1; }
int l_box(lua_State* L) {
  Args a{L, "box"};
  const double x = a.num(1);
  pushUd(L, a.none(2) ? Solid::box({x, x, x}) : Solid::box({x, a.num(2), a.num(3)}));
  return 1;
}
int l_cube(lua_State* L) { Args a{L, "cube"}; pushUd(L, Solid::cube(a.num(1))); return 1; }
int l_cylinder(lua_State* L) { Args a{L, "cylinder"}; pushUd(L, Solid::cylinder(a.num(1), a.num(2))); return 1; }
int l_cone(lua_State* L) { Args a{L, "cone"}; pushUd(L, Solid::cone(a.num(1), a.num(2))); return 1; }
int l_torus(lua_State* L) { Args a{L, "torus"}; pushUd(L, Solid::torus(a.num(1), a.num(2))); return 1; }
int l_prism(lua_State* L) { Args a{L, "prism"}; pushUd(L, Solid::prism(a.num(1), a.num(2))); return 1; }
int l_capsule(lua_State* L) { Args a{L, "capsule"}; pushUd(L, Solid::capsule(a.num(1), a.num(2))); return 1; }
int l_mesh(lua_State* L) {
  Args a{L, "mesh"};
  if (MeshPtr* m = testUd<MeshPtr>(L, 1)) {
    pushUd(L, Solid::mesh(**m, a.none(2) ? "mesh" : a.str(2)));
    return 1;
  }
  const std::string path = a.str(1);
  pushUd(L, Solid::mesh(readMesh(path), a.none(2) ? path : a.str(2)));
  return 1;
}
int l_spec(lua_State* L) { Args a{L, "spec"}; pushUd(L, parseSolidSpec(a.str(1))); return 1; }
int l_solid(lua_State* L) { Args a{L, "solid"}; pushUd(L, api::loadSolid(a.str(1))); return 1; }

template <int Op> int l_csg(lua_State* L) {
  static constexpr const char* names[] = {"union", "intersection", "difference"};
  Args a{L, names[Op]};
  const Solid x = a.ud<Solid>(1), y = a.ud<Solid>(2);
  pushUd(L, Op == 0 ? (x | y) : Op == 1 ? (x & y) : (x - y));
  return 1;
}

int l_translate(lua_State* L) { Args a{L, "translate", 1}; pushUd(L, a.ud<Solid>(1).translated(a.vec(2))); return 1; }
int l_rotate(lua_State* L) { Args a{L, "rotate", 1}; pushUd(L, a.ud<Solid>(1).rotatedDeg(a.vec(2))); return 1; }
int l_scale(lua_State* L) { Args a{L, "scale", 1}; pushUd(L, a.ud<Solid>(1).scaled(a.num(2))); return 1; }
int l_distance(lua_State* L) {
  Args a{L, "distance", 1};
  lua_pushnumber(L, a.ud<Solid>(1).distance(a.vec(2)));
  return 1;
}
int l_solid_bounds(lua_State* L) { Args a{L, "bounds", 1}; return pushBounds(L, a.ud<Solid>(1).bounds()); }
int l_describe(lua_State* L) {
  Args a{L, "describe", 1};
  const std::string s = a.ud<Solid>(1).describe();
  lua_pushlstring(L, s.data(), s.size());
  return 1;
}
int l_analytic(lua_State* L) { Args a{L, "analytic", 1}; lua_pushboolean(L, a.ud<Solid>(1).analytic()); return 1; }

// ---------- grids ----------

int l_voxelise(lua_State* L) {
  Args a{L, "voxelise"};
  const Solid s = a.solid(1);
  const api::Options o = a.options(2, "voxelise");
  pushUd(L, rasterise(s, api::latticeOptions(o, "voxelise")));
  return 1;
}
int l_read_grid(lua_State* L) { Args a{L, "read_grid"}; pushUd(L, api::readGrid(a.str(1))); return 1; }
int l_reinitialise(lua_State* L) {
  Args a{L, "reinitialise"};
  SdfGrid g = a.ud<SdfGrid>(1);
  reinitialise(g);
  pushUd(L, std::move(g));
  return 1;
}
int l_voxel_size(lua_State* L) { Args a{L, "voxel_size", 1}; lua_pushnumber(L, a.ud<SdfGrid>(1).voxelSize()); return 1; }
int l_dims(lua_State* L) {
  Args a{L, "dims", 1};
  const Coord d = a.ud<SdfGrid>(1).voxelDims();
  lua_pushinteger(L, d.i);
  lua_pushinteger(L, d.j);
  lua_pushinteger(L, d.k);
  return 3;
}
int l_origin(lua_State* L) { Args a{L, "origin", 1}; pushVec(L, a.ud<SdfGrid>(1).origin()); return 1; }
int l_grid_bounds(lua_State* L) { Args a{L, "bounds", 1}; return pushBounds(L, a.ud<SdfGrid>(1).worldBounds()); }
int l_leaf_count(lua_State* L) {
  Args a{L, "leaf_count", 1};
  lua_pushinteger(L, lua_Integer(a.ud<SdfGrid>(1).leafCount()));
  return 1;
}
int l_band(lua_State* L) { Args a{L, "band", 1}; lua_pushnumber(L, a.ud<SdfGrid>(1).bandwidth()); return 1; }
int l_memory_bytes(lua_State* L) {
  Args a{L, "memory_bytes", 1};
  lua_pushinteger(L, lua_Integer(a.ud<SdfGrid>(1).memoryBytes()));
  return 1;
}
int l_value(lua_State* L) { Args a{L, "value", 1}; lua_pushnumber(L, a.ud<SdfGrid>(1).sample(a.vec(2))); return 1; }
int l_grid_write(lua_State* L) { Args a{L, "write", 1}; api::writeGrid(a.str(2), a.ud<SdfGrid>(1)); return 0; }
int l_grid_tostring(lua_State* L) {
  Args a{L, "tostring", 1};
  const SdfGrid& g = a.ud<SdfGrid>(1);
  const Coord d = g.voxelDims();
  lua_pushfstring(L, "Grid(%d x %d x %d, voxel %f, %d leaves)", int(d.i), int(d.j), int(d.k), g.voxelSize(),
                  int(g.leafCount()));
  return 1;
}

// ---------- meshes ----------

int l_extract(lua_State* L) {
  Args a{L, "extract"};
  const SdfGrid& g = a.ud<SdfGrid>(1);
  const api::Options o = a.options(2, "extract");
  float iso = 0;
  if (auto it = o.find("iso"); it != o.end()) {
    const double* v = std::get_if<double>(&it->second);
    if (!v) throw Error("extract", "option 'iso' must be a number");
    if (!(std::fabs(*v) < g.background()))
      throw Error("extract", "option 'iso' must lie inside the narrow band (|iso| < " + std::to_string(g.background()) + ")");
    iso = float(*v);
  }
  pushUd(L, std::make_shared<TriMesh>(extractSurface(g, iso)));
  return 1;
}
int l_read_mesh(lua_State* L) { Args a{L, "read_mesh"}; pushUd(L, std::make_shared<TriMesh>(readMesh(a.str(1)))); return 1; }
int l_triangle_count(lua_State* L) {
  Args a{L, "triangle_count", 1};
  lua_pushinteger(L, lua_Integer(a.ud<MeshPtr>(1)->triangleCount()));
  return 1;
}
int l_vertex_count(lua_State* L) {
  Args a{L, "vertex_count", 1};
  lua_pushinteger(L, lua_Integer(a.ud<MeshPtr>(1)->vertexCount()));
  return 1;
}
int l_mesh_bounds(lua_State* L) { Args a{L, "bounds", 1}; return pushBounds(L, a.ud<MeshPtr>(1)->bounds()); }
int l_info(lua_State* L) {
  Args a{L, "info", 1};
  const MeshStats s = analyse(*a.ud<MeshPtr>(1));
  lua_createtable(L, 0, int(api::meshInfoFields().size()));
  for (const auto& f : api::meshInfoFields()) setField(L, std::string(f.name).c_str(), api::meshInfoValue(s, f.name), f.type);
  return 1;
}
int l_mesh_write(lua_State* L) { Args a{L, "write", 1}; api::writeSurface(a.str(2), *a.ud<MeshPtr>(1)); return 0; }
int l_mesh_tostring(lua_State* L) {
  Args a{L, "tostring", 1};
  lua_pushfstring(L, "Mesh(%d vertices, %d triangles)", int(a.ud<MeshPtr>(1)->vertexCount()),
                  int(a.ud<MeshPtr>(1)->triangleCount()));
  return 1;
}

// ---------- morphing ----------

int l_morph(lua_State* L) {
  Args a{L, "morph"};
  const Solid x = a.solid(1), y = a.solid(2);
  const api::MorphRequest req = api::morphRequest(a.options(3, "morph"));
  const api::MorphRun run = api::runMorph(x, y, req);
  const MorphResult& r = run.result;
  lua_createtable(L, int(r.frames.size()), 5);
  for (size_t i = 0; i < r.frames.size(); ++i) {
    lua_createtable(L, 0, int(api::frameFields().size()) + 1);
    for (const auto& f : api::frameFields())
      setField(L, std::string(f.name).c_str(), api::frameValue(r.frames[i], f.name), f.type);
    if (i < run.meshes.size()) {
      pushUd(L, run.meshes[i]);
      lua_setfield(L, -2, "mesh");
    }
    lua_rawseti(L, -2, lua_Integer(i + 1));
  }
  setField(L, "converged", r.converged, api::FieldType::Boolean);
  setField(L, "final_time", r.finalTime, api::FieldType::Number);
  setField(L, "steps", r.steps, api::FieldType::Integer);
  setField(L, "voxel_size", r.voxelSize, api::FieldType::Number);
  setString(L, "note", r.note);
  return 1;
}

int l_write_frames(lua_State* L) {
  Args a{L, "write_frames"};
  if (!lua_istable(L, 1)) a.fail(1, "table of frame records");
  const std::string path = a.str(2);
  std::vector<FrameRecord> frames;
  const lua_Unsigned n = lua_rawlen(L, 1);
  for (lua_Unsigned i = 1; i <= n; ++i) {
    if (lua_rawgeti(L, 1, lua_Integer(i)) != LUA_TTABLE)
      throw ArgError("write_frames: frame " + std::to_string(i) + " is not a frame record table");
    FrameRecord rec;
    for (const auto& f : api::frameFields()) {
      lua_pushlstring(L, f.name.data(), f.name.size());
      const int t = lua_rawget(L, -2);
      double v = 0;
      if (t == LUA_TNUMBER) v = lua_tonumber(L, -1);
      else if (t == LUA_TBOOLEAN) v = lua_toboolean(L, -1) ? 1 : 0;
      else
        throw ArgError("write_frames: frame " + std::to_string(i) + " has no field '" + std::string(f.name) + "'");
      lua_pop(L, 1);
      api::setFrameValue(rec, f.name, v);
    }
    lua_pop(L, 1);
    frames.push_back(rec);
  }
  api::writeFrames(path, frames);
  return 0;
}

// ---------- objectives ----------

int l_objective(lua_State* L) {
  Args a{L, "objective"};
  if (lua_type(L, 1) != LUA_TFUNCTION) a.fail(1, "function");
  const std::vector<std::string> names = a.names(2);
  const std::string name = a.none(3) ? "lua" : a.str(3);
  auto fn = std::make_shared<LuaFunction>();
  auto call = [fn](const std::string& stl, const std::string& dir) {
    std::lock_guard<std::mutex> lock(fn->mutex);
    lua_State* T = fn->thread;
    if (!T) throw Error("objective", "the Lua function is gone (its script has ended)");
    lua_settop(T, 0);
    lua_rawgeti(T, LUA_REGISTRYINDEX, fn->fnRef);
    lua_pushlstring(T, stl.data(), stl.size());
    lua_pushlstring(T, dir.data(), dir.size());
    if (lua_pcall(T, 2, 1, 0) != LUA_OK) {
      std::string msg = lua_type(T, -1) == LUA_TSTRING ? lua_tostring(T, -1) : "error object is not a string";
      lua_settop(T, 0);
      throw Error("objective", msg);
    }
    std::map<std::string, double> values;
    if (!lua_istable(T, -1)) {
      lua_settop(T, 0);
      throw Error("objective", "the function must return a table of name = number");
    }
    lua_pushnil(T);
    while (lua_next(T, 1) != 0) {
      if (lua_type(T, -2) == LUA_TSTRING && lua_type(T, -1) == LUA_TNUMBER)
        values[lua_tostring(T, -2)] = lua_tonumber(T, -1);
      lua_pop(T, 1);
    }
    lua_settop(T, 0);
    return values;
  };
  auto ev = std::make_shared<api::FunctionEvaluator>(name, names, call);
  // Only now touch the registry: nothing below throws.
  fn->thread = lua_newthread(L);
  fn->threadRef = luaL_ref(L, LUA_REGISTRYINDEX);
  lua_pushvalue(L, 1);
  fn->fnRef = luaL_ref(L, LUA_REGISTRYINDEX);
  pushUd(L, Objective{ev, fn});
  return 1;
}

int l_geometric(lua_State* L) {
  Args a{L, "geometric"};
  const std::vector<std::string> names = a.none(1) ? std::vector<std::string>{} : a.names(1);
  pushUd(L, Objective{api::geometricObjective(names, a.options(2, "geometric")), nullptr});
  return 1;
}

int l_command(lua_State* L) {
  Args a{L, "command"};
  const std::string cmd = a.str(1);
  const std::vector<std::string> names = a.none(2) ? std::vector<std::string>{} : a.names(2);
  pushUd(L, Objective{api::commandObjective(cmd, names, a.options(3, "command")), nullptr});
  return 1;
}

int l_openfoam(lua_State* L) {
  Args a{L, "openfoam"};
  pushUd(L, Objective{api::openfoamObjective(a.str(1), a.options(2, "openfoam")), nullptr});
  return 1;
}

int l_film_cooling_hole(lua_State* L) {
  Args a{L, "film_cooling_hole"};
  pushUd(L, api::filmCoolingHoleSolid(a.str(1), a.options(2, "film_cooling_hole")));
  return 1;
}

int l_film_cooling_region(lua_State* L) {
  Args a{L, "film_cooling_region"};
  pushUd(L, api::filmCoolingRegionSolid(a.options(1, "film_cooling_region")));
  return 1;
}

int l_optimise(lua_State* L) {
  Args a{L, "optimise"};
  if (!lua_istable(L, 1)) a.fail(1, "list of parent shapes");
  std::vector<Solid> parents;
  std::vector<std::string> sources;
  const lua_Unsigned n = lua_rawlen(L, 1);
  for (lua_Unsigned i = 1; i <= n; ++i) {
    lua_rawgeti(L, 1, lua_Integer(i));
    const int top = lua_gettop(L);
    if (lua_type(L, top) == LUA_TSTRING) sources.emplace_back(lua_tostring(L, top));
    else if (Solid* s = testUd<Solid>(L, top)) sources.push_back(s->describe());
    else sources.push_back("mesh");
    try {
      parents.push_back(a.solid(top));
    } catch (const ArgError&) {
      throw ArgError("optimise: parent " + std::to_string(i) + " is not a Solid, Mesh or spec string");
    }
    lua_pop(L, 1);
  }
  Objective& o = a.ud<Objective>(2);
  const api::Options opts = a.options(3, "optimise");
  const api::OptimiseRun run = api::runOptimise(parents, sources, o.evaluator, opts);
  const OptimizeResult& r = run.result;
  lua_createtable(L, 0, 9);
  setField(L, "best_id", double(r.bestId), api::FieldType::Integer);
  setField(L, "best", r.best, api::FieldType::Number);
  setString(L, "best_stl", run.bestStl);
  lua_createtable(L, 0, int(run.bestObjectives.size()));
  for (const auto& [k, v] : run.bestObjectives) setField(L, k.c_str(), v, api::FieldType::Number);
  lua_setfield(L, -2, "best_objectives");
  setField(L, "generations", double(r.generations.size()), api::FieldType::Integer);
  setField(L, "evaluations", double(r.evaluations), api::FieldType::Integer);
  setField(L, "cache_hits", double(r.cacheHits), api::FieldType::Integer);
  lua_createtable(L, int(r.pareto.size()), 0);
  for (size_t i = 0; i < r.pareto.size(); ++i) {
    lua_pushinteger(L, lua_Integer(r.pareto[i]));
    lua_rawseti(L, -2, lua_Integer(i + 1));
  }
  lua_setfield(L, -2, "pareto");
  setString(L, "stop_reason", r.stopReason);
  return 1;
}

int l_objective_gc(lua_State* L) {
  if (Objective* o = testUd<Objective>(L, 1)) {
    if (o->fn) {
      std::lock_guard<std::mutex> lock(o->fn->mutex);
      luaL_unref(L, LUA_REGISTRYINDEX, o->fn->fnRef);
      luaL_unref(L, LUA_REGISTRYINDEX, o->fn->threadRef);
      o->fn->thread = nullptr;
    }
    o->~Objective();
  }
  return 0;
}

int l_objective_name(lua_State* L) {
  Args a{L, "name", 1};
  const std::string n = a.ud<Objective>(1).evaluator->name();
  lua_pushlstring(L, n.data(), n.size());
  return 1;
}
int l_objective_names(lua_State* L) {
  Args a{L, "objective_names", 1};
  const auto names = a.ud<Objective>(1).evaluator->objectiveNames();
  lua_createtable(L, int(names.size()), 0);
  for (size_t i = 0; i < names.size(); ++i) {
    lua_pushlstring(L, names[i].data(), names[i].size());
    lua_rawseti(L, -2, lua_Integer(i + 1));
  }
  return 1;
}

int l_evaluate(lua_State* L) {
  Args a{L, "evaluate"};
  Objective& o = a.ud<Objective>(1);
  MeshPtr mesh;
  std::string path;
  if (MeshPtr* m = testUd<MeshPtr>(L, 2)) mesh = *m;
  else if (lua_type(L, 2) == LUA_TSTRING) path = a.str(2);
  else a.fail(2, "Mesh or STL path");
  const api::EvaluateRequest req = api::evaluateRequest(a.options(3, "evaluate"));
  const Evaluation e = api::evaluateShape(*o.evaluator, mesh.get(), path, req.workDir, req.seed);
  lua_createtable(L, 0, 5);
  setField(L, "ok", e.ok(), api::FieldType::Boolean);
  lua_createtable(L, 0, int(e.objectives.size()));
  for (const auto& [k, v] : e.objectives) setField(L, k.c_str(), v, api::FieldType::Number);
  lua_setfield(L, -2, "objectives");
  setString(L, "reason", e.reason);
  setField(L, "seconds", e.seconds, api::FieldType::Number);
  setString(L, "work_dir", e.workDir);
  return 1;
}

int l_operations(lua_State* L) {
  lua_newtable(L);
  lua_Integer i = 0;
  for (const auto& op : api::operations()) {
    if (op.scope != api::Scope::Module || op.pythonOnly) continue;
    lua_pushlstring(L, op.name.data(), op.name.size());
    lua_rawseti(L, -2, ++i);
  }
  return 1;
}

template <class T> int l_gc(lua_State* L) {
  if (T* p = testUd<T>(L, 1)) p->~T();
  return 0;
}

// ---------- registration ----------

#define LM_FN(name, f) {name, guarded<f>}

const luaL_Reg kModule[] = {
    LM_FN("sphere", l_sphere), LM_FN("box", l_box), LM_FN("cube", l_cube), LM_FN("cylinder", l_cylinder),
    LM_FN("cone", l_cone), LM_FN("torus", l_torus), LM_FN("prism", l_prism), LM_FN("capsule", l_capsule),
    LM_FN("mesh", l_mesh), LM_FN("spec", l_spec), LM_FN("solid", l_solid), LM_FN("union", l_csg<0>),
    LM_FN("intersection", l_csg<1>), LM_FN("difference", l_csg<2>), LM_FN("voxelise", l_voxelise),
    LM_FN("read_grid", l_read_grid), LM_FN("reinitialise", l_reinitialise), LM_FN("extract", l_extract),
    LM_FN("read_mesh", l_read_mesh), LM_FN("morph", l_morph), LM_FN("write_frames", l_write_frames),
    LM_FN("objective", l_objective), LM_FN("evaluate", l_evaluate), LM_FN("geometric", l_geometric),
    LM_FN("command", l_command), LM_FN("openfoam", l_openfoam), LM_FN("film_cooling_hole", l_film_cooling_hole),
    LM_FN("film_cooling_region", l_film_cooling_region), LM_FN("optimise", l_optimise), LM_FN("operations", l_operations),
    {nullptr, nullptr}};

const luaL_Reg kSolidMethods[] = {
    LM_FN("translate", l_translate), LM_FN("rotate", l_rotate), LM_FN("scale", l_scale),
    LM_FN("distance", l_distance), LM_FN("bounds", l_solid_bounds), LM_FN("describe", l_describe),
    LM_FN("analytic", l_analytic), {nullptr, nullptr}};
const luaL_Reg kSolidMeta[] = {
    LM_FN("__add", l_csg<0>), LM_FN("__bor", l_csg<0>), LM_FN("__mul", l_csg<1>), LM_FN("__band", l_csg<1>),
    LM_FN("__sub", l_csg<2>), LM_FN("__tostring", l_describe), {"__gc", l_gc<Solid>}, {nullptr, nullptr}};

const luaL_Reg kGridMethods[] = {
    LM_FN("voxel_size", l_voxel_size), LM_FN("dims", l_dims), LM_FN("origin", l_origin),
    LM_FN("bounds", l_grid_bounds), LM_FN("leaf_count", l_leaf_count), LM_FN("band", l_band),
    LM_FN("memory_bytes", l_memory_bytes), LM_FN("value", l_value), LM_FN("write", l_grid_write),
    {nullptr, nullptr}};
const luaL_Reg kGridMeta[] = {LM_FN("__tostring", l_grid_tostring), {"__gc", l_gc<SdfGrid>}, {nullptr, nullptr}};

const luaL_Reg kMeshMethods[] = {
    LM_FN("triangle_count", l_triangle_count), LM_FN("vertex_count", l_vertex_count),
    LM_FN("bounds", l_mesh_bounds), LM_FN("info", l_info), LM_FN("write", l_mesh_write), {nullptr, nullptr}};
const luaL_Reg kMeshMeta[] = {LM_FN("__tostring", l_mesh_tostring), {"__gc", l_gc<MeshPtr>}, {nullptr, nullptr}};

const luaL_Reg kObjectiveMethods[] = {
    LM_FN("name", l_objective_name), LM_FN("objective_names", l_objective_names), {nullptr, nullptr}};
const luaL_Reg kObjectiveMeta[] = {{"__gc", l_objective_gc}, {nullptr, nullptr}};

#undef LM_FN

void newType(lua_State* L, const char* meta, const luaL_Reg* methods, const luaL_Reg* metamethods) {
  luaL_newmetatable(L, meta);
  luaL_setfuncs(L, metamethods, 0);
  lua_newtable(L);  // (luaL_newlib needs a literal array)
  luaL_setfuncs(L, methods, 0);
  lua_setfield(L, -2, "__index");
  // getmetatable() answers this string: a script cannot reach __gc (calling it twice would free twice)
  // or replace the methods.
  lua_pushstring(L, meta);
  lua_setfield(L, -2, "__metatable");
  lua_pop(L, 1);
}

// Runs inside lua_pcall: standard libraries, the lm table, package.loaded.levelmorph.
int openAll(lua_State* L) {
  luaL_openlibs(L);
  newType(L, Type<Solid>::meta, kSolidMethods, kSolidMeta);
  newType(L, Type<SdfGrid>::meta, kGridMethods, kGridMeta);
  newType(L, Type<MeshPtr>::meta, kMeshMethods, kMeshMeta);
  newType(L, Type<Objective>::meta, kObjectiveMethods, kObjectiveMeta);
  luaL_newlib(L, kModule);
  lua_pushstring(L, "0.1.0");
  lua_setfield(L, -2, "version");
  lua_pushvalue(L, -1);
  lua_setglobal(L, "lm");
  luaL_getsubtable(L, LUA_REGISTRYINDEX, LUA_LOADED_TABLE);
  lua_pushvalue(L, -2);
  lua_setfield(L, -2, "levelmorph");
  lua_pop(L, 2);
  return 0;
}

// ---------- running ----------

struct StateGuard {
  lua_State* L;
  ~StateGuard() { lua_close(L); }
};

lua_State* newState() {
  lua_State* L = luaL_newstate();
  if (!L) throw Error("lua", "cannot create a Lua state (out of memory)");
  lua_pushcfunction(L, openAll);
  if (lua_pcall(L, 0, 0, 0) != LUA_OK) {
    lua_close(L);
    throw Error("lua", "cannot open the Lua libraries");
  }
  return L;
}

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

nlohmann::json toJson(lua_State* L, int i, int depth) {
  i = lua_absindex(L, i);
  switch (lua_type(L, i)) {
    case LUA_TNIL:
    case LUA_TNONE: return nullptr;
    case LUA_TBOOLEAN: return bool(lua_toboolean(L, i));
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
        if (lua_type(L, -2) == LUA_TSTRING) key = lua_tostring(L, -2);
        else if (lua_type(L, -2) == LUA_TNUMBER) {
          lua_pushvalue(L, -2);  // convert a copy: lua_next needs the key unchanged
          key = lua_tostring(L, -1);
          lua_pop(L, 1);
        } else key = typeName(L, -2);
        o[key] = toJson(L, -1, depth + 1);
        lua_pop(L, 1);
      }
      return o;
    }
    default:
      if (Solid* s = testUd<Solid>(L, i)) return s->describe();
      if (MeshPtr* m = testUd<MeshPtr>(L, i))
        return "Mesh(" + std::to_string((*m)->triangleCount()) + " triangles)";
      return typeName(L, i);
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
    if (lua_type(L, -1) == LUA_TSTRING || lua_type(L, -1) == LUA_TNUMBER) msg = lua_tostring(L, -1);
    else msg = "error object is a " + typeName(L, -1) + " value";
    throw scriptError(msg, display);
  }
  return toJson(L, -1, 0);
}

}  // namespace

nlohmann::json runFile(const std::string& path, const std::vector<std::string>& args) {
  {
    std::ifstream probe(path);
    if (!probe) throw Error(path, "cannot read the script");
  }
  StateGuard g{newState()};
  const int status = luaL_loadfilex(g.L, path.c_str(), "t");
  return runLoaded(g.L, status, path, args);
}

nlohmann::json runString(const std::string& code, const std::string& chunkName, const std::vector<std::string>& args) {
  StateGuard g{newState()};
  const std::string name = "=" + chunkName;
  const int status = luaL_loadbufferx(g.L, code.data(), code.size(), name.c_str(), "t");
  return runLoaded(g.L, status, chunkName, args);
}

std::vector<std::string> registeredNames() {
  std::vector<std::string> out;
  for (const luaL_Reg* r = kModule; r->name; ++r) out.emplace_back(r->name);
  auto add = [&](const char* type, const luaL_Reg* regs) {
    for (const luaL_Reg* r = regs; r->name; ++r) out.push_back(std::string(type) + "." + r->name);
  };
  add("Solid", kSolidMethods);
  add("Solid", kSolidMeta);
  add("Grid", kGridMethods);
  add("Mesh", kMeshMethods);
  add("Objective", kObjectiveMethods);
  return out;
}

}  // namespace lm::lua
