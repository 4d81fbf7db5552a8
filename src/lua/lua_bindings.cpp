// Lua 5.4 bindings over the plain C API (sol2 is not packaged in Debian 12): the operations of
// include/levelmorph/api.h as Lua functions and methods, and their registration. The userdata types,
// argument checks and the guard are in lua_support.h; states, the sandbox and running scripts in
// lua_runner.cpp.
#include <cmath>
#include <cstring>
#include <mutex>

#include "levelmorph/api.h"
#include "levelmorph/error.h"
#include "levelmorph/lua.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/reinitialise.h"
#include "lua_support.h"

namespace lm::lua {

using namespace detail;

namespace {

// ---------- solids ----------

int l_sphere(lua_State* L) {
  Args a{L, "sphere"};
  pushUd(L, Solid::sphere(a.num(1)));
  return 1;
}
int l_box(lua_State* L) {
  Args a{L, "box"};
  const double x = a.num(1);
  pushUd(L, a.none(2) ? Solid::box({x, x, x}) : Solid::box({x, a.num(2), a.num(3)}));
  return 1;
}
int l_cube(lua_State* L) {
  Args a{L, "cube"};
  pushUd(L, Solid::cube(a.num(1)));
  return 1;
}
int l_cylinder(lua_State* L) {
  Args a{L, "cylinder"};
  pushUd(L, Solid::cylinder(a.num(1), a.num(2)));
  return 1;
}
int l_cone(lua_State* L) {
  Args a{L, "cone"};
  pushUd(L, Solid::cone(a.num(1), a.num(2)));
  return 1;
}
int l_torus(lua_State* L) {
  Args a{L, "torus"};
  pushUd(L, Solid::torus(a.num(1), a.num(2)));
  return 1;
}
int l_prism(lua_State* L) {
  Args a{L, "prism"};
  pushUd(L, Solid::prism(a.num(1), a.num(2)));
  return 1;
}
int l_capsule(lua_State* L) {
  Args a{L, "capsule"};
  pushUd(L, Solid::capsule(a.num(1), a.num(2)));
  return 1;
}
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
int l_spec(lua_State* L) {
  Args a{L, "spec"};
  pushUd(L, parseSolidSpec(a.str(1)));
  return 1;
}
int l_solid(lua_State* L) {
  Args a{L, "solid"};
  pushUd(L, api::loadSolid(a.str(1)));
  return 1;
}

template <int Op>
int l_csg(lua_State* L) {
  static constexpr const char* names[] = {"union", "intersection", "difference"};
  Args a{L, names[Op]};
  const Solid x = a.ud<Solid>(1), y = a.ud<Solid>(2);
  pushUd(L, Op == 0 ? (x | y) : Op == 1 ? (x & y) : (x - y));
  return 1;
}

int l_translate(lua_State* L) {
  Args a{L, "translate", 1};
  pushUd(L, a.ud<Solid>(1).translated(a.vec(2)));
  return 1;
}
int l_rotate(lua_State* L) {
  Args a{L, "rotate", 1};
  pushUd(L, a.ud<Solid>(1).rotatedDeg(a.vec(2)));
  return 1;
}
int l_scale(lua_State* L) {
  Args a{L, "scale", 1};
  pushUd(L, a.ud<Solid>(1).scaled(a.num(2)));
  return 1;
}
int l_distance(lua_State* L) {
  Args a{L, "distance", 1};
  lua_pushnumber(L, a.ud<Solid>(1).distance(a.vec(2)));
  return 1;
}
int l_solid_bounds(lua_State* L) {
  Args a{L, "bounds", 1};
  return pushBounds(L, a.ud<Solid>(1).bounds());
}
int l_describe(lua_State* L) {
  Args a{L, "describe", 1};
  const std::string s = a.ud<Solid>(1).describe();
  lua_pushlstring(L, s.data(), s.size());
  return 1;
}
int l_analytic(lua_State* L) {
  Args a{L, "analytic", 1};
  lua_pushboolean(L, a.ud<Solid>(1).analytic());
  return 1;
}

// ---------- grids ----------

// `op`: the name the script called it by (its own or the alias, api.h), which its messages then name.
int voxelizeAs(lua_State* L, const char* op) {
  Args a{L, op};
  const Solid s = a.solid(1);
  const api::Options o = a.options(2, op);
  pushUd(L, rasterise(s, withMemoryLimit(L, api::latticeOptions(o, op)), timeLimitCheck(L)));
  return 1;
}
int l_voxelize(lua_State* L) { return voxelizeAs(L, "voxelize"); }
int l_voxelise(lua_State* L) { return voxelizeAs(L, "voxelise"); }
int l_read_grid(lua_State* L) {
  Args a{L, "read_grid"};
  pushUd(L, api::readGrid(a.str(1)));
  return 1;
}
int l_reinitialise(lua_State* L) {
  Args a{L, "reinitialise"};
  SdfGrid g = a.ud<SdfGrid>(1);
  reinitialise(g);
  pushUd(L, std::move(g));
  return 1;
}
int l_voxel_size(lua_State* L) {
  Args a{L, "voxel_size", 1};
  lua_pushnumber(L, a.ud<SdfGrid>(1).voxelSize());
  return 1;
}
int l_dims(lua_State* L) {
  Args a{L, "dims", 1};
  const Coord d = a.ud<SdfGrid>(1).voxelDims();
  lua_pushinteger(L, d.i);
  lua_pushinteger(L, d.j);
  lua_pushinteger(L, d.k);
  return 3;
}
int l_origin(lua_State* L) {
  Args a{L, "origin", 1};
  pushVec(L, a.ud<SdfGrid>(1).origin());
  return 1;
}
int l_grid_bounds(lua_State* L) {
  Args a{L, "bounds", 1};
  return pushBounds(L, a.ud<SdfGrid>(1).worldBounds());
}
int l_leaf_count(lua_State* L) {
  Args a{L, "leaf_count", 1};
  lua_pushinteger(L, lua_Integer(a.ud<SdfGrid>(1).leafCount()));
  return 1;
}
int l_band(lua_State* L) {
  Args a{L, "band", 1};
  lua_pushnumber(L, a.ud<SdfGrid>(1).bandwidth());
  return 1;
}
int l_memory_bytes(lua_State* L) {
  Args a{L, "memory_bytes", 1};
  lua_pushinteger(L, lua_Integer(a.ud<SdfGrid>(1).memoryBytes()));
  return 1;
}
int l_value(lua_State* L) {
  Args a{L, "value", 1};
  lua_pushnumber(L, a.ud<SdfGrid>(1).sample(a.vec(2)));
  return 1;
}
int l_grid_write(lua_State* L) {
  Args a{L, "write", 1};
  api::writeGrid(a.str(2), a.ud<SdfGrid>(1));
  return 0;
}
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
      throw Error("extract",
                  "option 'iso' must lie inside the narrow band (|iso| < " + std::to_string(g.background()) + ")");
    iso = float(*v);
  }
  pushUd(L, std::make_shared<TriMesh>(extractSurface(g, iso)));
  return 1;
}
int l_read_mesh(lua_State* L) {
  Args a{L, "read_mesh"};
  pushUd(L, std::make_shared<TriMesh>(readMesh(a.str(1))));
  return 1;
}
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
int l_mesh_bounds(lua_State* L) {
  Args a{L, "bounds", 1};
  return pushBounds(L, a.ud<MeshPtr>(1)->bounds());
}
int l_info(lua_State* L) {
  Args a{L, "info", 1};
  const MeshStats s = analyse(*a.ud<MeshPtr>(1));
  lua_createtable(L, 0, int(api::meshInfoFields().size()));
  for (const auto& f : api::meshInfoFields())
    setField(L, std::string(f.name).c_str(), api::meshInfoValue(s, f.name), f.type);
  return 1;
}
int l_mesh_write(lua_State* L) {
  Args a{L, "write", 1};
  api::writeSurface(a.str(2), *a.ud<MeshPtr>(1));
  return 0;
}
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
  api::MorphRequest req = api::morphRequest(a.options(3, "morph"));
  req.options.lattice = withMemoryLimit(L, req.options.lattice);
  const api::MorphRun run = api::runMorph(x, y, req, timeLimitCheck(L));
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
      if (t == LUA_TNUMBER)
        v = lua_tonumber(L, -1);
      else if (t == LUA_TBOOLEAN)
        v = lua_toboolean(L, -1) ? 1 : 0;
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
    std::lock_guard<std::recursive_mutex> lock(fn->mutex);
    lua_State* T = fn->thread;
    if (!T || fn->dead)
      throw Error("objective", "the Lua function is gone (its Objective was collected or the script has ended)");
    // With the debug library a script can clear the registry slot that keeps the thread alive; a thread
    // collected that way must not be resumed. (The main thread is blocked in the C function that is
    // evaluating, and the lock serialises these calls, so touching its stack here is safe.)
    lua_rawgeti(fn->main, LUA_REGISTRYINDEX, fn->threadRef);
    const bool held = lua_tothread(fn->main, -1) == T;
    lua_pop(fn->main, 1);
    if (!held) throw Error("objective", "the Lua function is gone (its registry entry was removed)");
    struct Active {
      LuaFunction& f;
      explicit Active(LuaFunction& g) : f(g) { ++f.active; }
      ~Active() { --f.active; }
    } active(*fn);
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
  fn->main = stateInfo(L).main;  // the registry's LUA_RIDX_MAINTHREAD is a script's to change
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

// `op` as for voxelizeAs.
int optimizeAs(lua_State* L, const char* op) {
  Args a{L, op};
  if (!lua_istable(L, 1)) a.fail(1, "list of parent shapes");
  std::vector<Solid> parents;
  std::vector<std::string> sources;
  const lua_Unsigned n = lua_rawlen(L, 1);
  for (lua_Unsigned i = 1; i <= n; ++i) {
    lua_rawgeti(L, 1, lua_Integer(i));
    const int top = lua_gettop(L);
    if (lua_type(L, top) == LUA_TSTRING)
      sources.emplace_back(lua_tostring(L, top));
    else if (Solid* s = testUd<Solid>(L, top))
      sources.push_back(s->describe());
    else
      sources.push_back("mesh");
    try {
      parents.push_back(a.solid(top));
    } catch (const ArgError&) {
      throw ArgError(std::string(op) + ": parent " + std::to_string(i) + " is not a Solid, Mesh or spec string");
    }
    lua_pop(L, 1);
  }
  // A copy: the objective's Lua function runs during the call and may finalise the Objective.
  const std::shared_ptr<Evaluator> evaluator = a.ud<Objective>(2).evaluator;
  const api::Options opts = a.options(3, op);
  const api::OptimizeRun run = api::runOptimize(parents, sources, evaluator, opts, op);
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
int l_optimize(lua_State* L) { return optimizeAs(L, "optimize"); }
int l_optimise(lua_State* L) { return optimizeAs(L, "optimise"); }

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
  // A copy: the objective's Lua function runs during the call and may finalise the Objective.
  const std::shared_ptr<Evaluator> evaluator = a.ud<Objective>(1).evaluator;
  MeshPtr mesh;
  std::string path;
  if (MeshPtr* m = testUd<MeshPtr>(L, 2))
    mesh = *m;
  else if (lua_type(L, 2) == LUA_TSTRING)
    path = a.str(2);
  else
    a.fail(2, "Mesh or STL path");
  const api::EvaluateRequest req = api::evaluateRequest(a.options(3, "evaluate"));
  const Evaluation e = api::evaluateShape(*evaluator, mesh.get(), path, req.workDir, req.seed, req.startFrom);
  lua_createtable(L, 0, 6);
  setField(L, "ok", e.ok(), api::FieldType::Boolean);
  lua_createtable(L, 0, int(e.objectives.size()));
  for (const auto& [k, v] : e.objectives) setField(L, k.c_str(), v, api::FieldType::Number);
  lua_setfield(L, -2, "objectives");
  setString(L, "reason", e.reason);
  setField(L, "seconds", e.seconds, api::FieldType::Number);
  setString(L, "work_dir", e.workDir);
  setString(L, "started_from", e.startedFrom);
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

// __gc of every type. It finalises whichever of our types the argument's tag says it is, not what the
// metatable claims (debug.setmetatable can give a Grid the Solid's), and is idempotent
// (debug.getmetatable reaches __gc; a script may call it twice, or on anything).
//
// An Objective's registry references go only when no call of its function is running: a finaliser run
// from inside the function (an explicit __gc there, or a collection during it) marks the function dead
// instead, and the references go with the state.
int l_gc(lua_State* L) {
  if (Box<Objective>* b = boxAt<Objective>(L, 1); b && b->alive && b->value.fn) {
    LuaFunction& fn = *b->value.fn;
    std::unique_lock<std::recursive_mutex> lock(fn.mutex, std::try_to_lock);
    if (lock && fn.active == 0) {
      luaL_unref(L, LUA_REGISTRYINDEX, fn.fnRef);
      luaL_unref(L, LUA_REGISTRYINDEX, fn.threadRef);
      fn.thread = nullptr;
    } else {
      fn.dead = true;
    }
  }
  finalise<Objective>(L, 1);
  finalise<Solid>(L, 1);
  finalise<SdfGrid>(L, 1);
  finalise<MeshPtr>(L, 1);
  return 0;
}

// ---------- registration ----------

#define LM_FN(name, f) \
  { name, guarded<f> }

const luaL_Reg kModule[] = {LM_FN("sphere", l_sphere),
                            LM_FN("box", l_box),
                            LM_FN("cube", l_cube),
                            LM_FN("cylinder", l_cylinder),
                            LM_FN("cone", l_cone),
                            LM_FN("torus", l_torus),
                            LM_FN("prism", l_prism),
                            LM_FN("capsule", l_capsule),
                            LM_FN("mesh", l_mesh),
                            LM_FN("spec", l_spec),
                            LM_FN("solid", l_solid),
                            LM_FN("union", l_csg<0>),
                            LM_FN("intersection", l_csg<1>),
                            LM_FN("difference", l_csg<2>),
                            LM_FN("voxelize", l_voxelize),
                            LM_FN("voxelise", l_voxelise),
                            LM_FN("read_grid", l_read_grid),
                            LM_FN("reinitialise", l_reinitialise),
                            LM_FN("extract", l_extract),
                            LM_FN("read_mesh", l_read_mesh),
                            LM_FN("morph", l_morph),
                            LM_FN("write_frames", l_write_frames),
                            LM_FN("objective", l_objective),
                            LM_FN("evaluate", l_evaluate),
                            LM_FN("geometric", l_geometric),
                            LM_FN("command", l_command),
                            LM_FN("openfoam", l_openfoam),
                            LM_FN("film_cooling_hole", l_film_cooling_hole),
                            LM_FN("film_cooling_region", l_film_cooling_region),
                            LM_FN("optimize", l_optimize),
                            LM_FN("optimise", l_optimise),
                            LM_FN("operations", l_operations),
                            {nullptr, nullptr}};

const luaL_Reg kSolidMethods[] = {LM_FN("translate", l_translate), LM_FN("rotate", l_rotate),
                                  LM_FN("scale", l_scale),         LM_FN("distance", l_distance),
                                  LM_FN("bounds", l_solid_bounds), LM_FN("describe", l_describe),
                                  LM_FN("analytic", l_analytic),   {nullptr, nullptr}};
const luaL_Reg kSolidMeta[] = {
    LM_FN("__add", l_csg<0>), LM_FN("__bor", l_csg<0>),        LM_FN("__mul", l_csg<1>), LM_FN("__band", l_csg<1>),
    LM_FN("__sub", l_csg<2>), LM_FN("__tostring", l_describe), {"__gc", l_gc},           {nullptr, nullptr}};

const luaL_Reg kGridMethods[] = {LM_FN("voxel_size", l_voxel_size),
                                 LM_FN("dims", l_dims),
                                 LM_FN("origin", l_origin),
                                 LM_FN("bounds", l_grid_bounds),
                                 LM_FN("leaf_count", l_leaf_count),
                                 LM_FN("band", l_band),
                                 LM_FN("memory_bytes", l_memory_bytes),
                                 LM_FN("value", l_value),
                                 LM_FN("write", l_grid_write),
                                 {nullptr, nullptr}};
const luaL_Reg kGridMeta[] = {LM_FN("__tostring", l_grid_tostring), {"__gc", l_gc}, {nullptr, nullptr}};

const luaL_Reg kMeshMethods[] = {LM_FN("triangle_count", l_triangle_count),
                                 LM_FN("vertex_count", l_vertex_count),
                                 LM_FN("bounds", l_mesh_bounds),
                                 LM_FN("info", l_info),
                                 LM_FN("write", l_mesh_write),
                                 {nullptr, nullptr}};
const luaL_Reg kMeshMeta[] = {LM_FN("__tostring", l_mesh_tostring), {"__gc", l_gc}, {nullptr, nullptr}};

const luaL_Reg kObjectiveMethods[] = {
    LM_FN("name", l_objective_name), LM_FN("objective_names", l_objective_names), {nullptr, nullptr}};
const luaL_Reg kObjectiveMeta[] = {{"__gc", l_gc}, {nullptr, nullptr}};

#undef LM_FN

void newType(lua_State* L, const char* meta, const luaL_Reg* methods, const luaL_Reg* metamethods) {
  luaL_newmetatable(L, meta);
  luaL_setfuncs(L, metamethods, 0);
  lua_newtable(L);  // (luaL_newlib needs a literal array)
  luaL_setfuncs(L, methods, 0);
  lua_setfield(L, -2, "__index");
  // getmetatable() answers this string, so a script without the debug library cannot reach __gc or
  // replace the methods; with it, debug.getmetatable can, which l_gc and the tags make harmless.
  lua_pushstring(L, meta);
  lua_setfield(L, -2, "__metatable");
  lua_pop(L, 1);
}

}  // namespace

void detail::openModule(lua_State* L, bool sandbox) {
  newType(L, Type<Solid>::meta, kSolidMethods, kSolidMeta);
  newType(L, Type<SdfGrid>::meta, kGridMethods, kGridMeta);
  newType(L, Type<MeshPtr>::meta, kMeshMethods, kMeshMeta);
  newType(L, Type<Objective>::meta, kObjectiveMethods, kObjectiveMeta);
  luaL_newlib(L, kModule);
  if (sandbox) {
    // lm.command runs any shell command: os.execute by another name.
    lua_pushnil(L);
    lua_setfield(L, -2, "command");
  }
  lua_pushstring(L, "0.1.0");
  lua_setfield(L, -2, "version");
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
