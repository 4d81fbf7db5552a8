// The scripting API's single source of truth (see include/levelmorph/api.h). The Lua bindings live next to
// this file; the Python module (python/) links this library for the same table and helpers.
#include "levelmorph/api.h"

#include <stdlib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluator_spec.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/morph_run.h"
#include "levelmorph/objectives.h"
#include "levelmorph/store.h"
#include "levelmorph/vdb_io.h"
#include "levelmorph/vtk_io.h"
#include "api_options.h"

namespace lm::api {

namespace fs = std::filesystem;

namespace {

using S = Scope;

// clang-format off
const Operation kOperations[] = {
  // solids
  {"sphere",       S::Module, "r",                        "Solid", "sphere of radius r at the origin"},
  {"box",          S::Module, "x, y, z  (or one size)",   "Solid", "box with full side lengths x, y, z, centred"},
  {"cube",         S::Module, "side",                     "Solid", "cube of the given side, centred"},
  {"cylinder",     S::Module, "r, h",                     "Solid", "cylinder along z, radius r, height h"},
  {"cone",         S::Module, "r, h",                     "Solid", "cone along z: base radius r at z = -h/2, apex at +h/2"},
  {"torus",        S::Module, "R, r",                     "Solid", "torus in the xy plane, major radius R, minor r"},
  {"prism",        S::Module, "side, h",                  "Solid", "equilateral triangular prism along z (a vertex towards +x)"},
  {"capsule",      S::Module, "r, h",                     "Solid", "capsule: segment of length h along z, radius r"},
  {"mesh",         S::Module, "path | Mesh [, name]",     "Solid", "a triangle mesh (file or Mesh) as a solid"},
  {"spec",         S::Module, "text",                     "Solid", "parse a primitive spec, e.g. \"cylinder:r=0.3,h=1,at=0,0,0.1\""},
  {"solid",        S::Module, "input",                    "Solid", "a primitive spec or a mesh file, as the CLI's INPUT"},
  {"union",        S::Module, "a, b",                     "Solid", "CSG union (also a + b, a | b)"},
  {"intersection", S::Module, "a, b",                     "Solid", "CSG intersection (also a * b, a & b)"},
  {"difference",   S::Module, "a, b",                     "Solid", "CSG difference a minus b (also a - b)"},
  {"translate",    S::Solid,  "x, y, z",                  "Solid", "moved copy"},
  {"rotate",       S::Solid,  "rx, ry, rz",               "Solid", "rotated copy: degrees about x, then y, then z (fixed axes)"},
  {"scale",        S::Solid,  "s",                        "Solid", "uniformly scaled copy (about the origin)"},
  {"distance",     S::Solid,  "x, y, z",                  "number", "signed distance at a world point (negative inside); Python also takes an (N,3) array"},
  {"bounds",       S::Solid,  "",                         "lo, hi", "bounding box corners {x,y,z} (Python: a tuple of two tuples)"},
  {"describe",     S::Solid,  "",                         "string", "one-line spec of the tree, e.g. \"union(sphere:r=0.5, ...)\""},
  {"analytic",     S::Solid,  "",                         "boolean", "true when the tree has no mesh leaves (distance() works)"},
  // grids
  {"voxelise",     S::Module, "solid | Mesh [, {res=, voxel=, band=}]", "Grid", "rasterise to a narrow-band signed distance grid"},
  {"read_grid",    S::Module, "path",                     "Grid", "read an OpenVDB level set (.vdb)"},
  {"reinitialise", S::Module, "grid",                     "Grid", "copy with |grad phi| = 1 restored around the zero level set"},
  {"voxel_size",   S::Grid,   "",                         "number", "voxel size h (world units)"},
  {"dims",         S::Grid,   "",                         "i, j, k", "samples along x, y, z (Python: a tuple)"},
  {"origin",       S::Grid,   "",                         "{x,y,z}", "world position of sample (0,0,0)"},
  {"bounds",       S::Grid,   "",                         "lo, hi", "box spanned by all samples"},
  {"leaf_count",   S::Grid,   "",                         "integer", "allocated 8^3 leaves (narrow band blocks)"},
  {"band",         S::Grid,   "",                         "number", "narrow-band half-width, voxels"},
  {"memory_bytes", S::Grid,   "",                         "integer", "memory the grid holds"},
  {"value",        S::Grid,   "x, y, z",                  "number", "trilinear value at a world point (clamped to the domain)"},
  {"write",        S::Grid,   "path",                     "",      "write .vdb (OpenVDB) or .vti (ParaView)"},
  {"leaf_values",  S::Grid,   "",                         "ndarray (L,8,8,8) float32", "zero-copy view of the leaf values, indexed [leaf, z, y, x]", true},
  {"leaf_blocks",  S::Grid,   "",                         "ndarray (L,3) int32", "block coordinates (i, j, k) of each leaf; sample = 8 * block + local", true},
  {"dense",        S::Grid,   "[lo, hi]",                 "ndarray (nz,ny,nx) float32", "dense copy of the samples (inside the world box lo..hi if given), indexed [k, j, i]", true},
  // meshes
  {"extract",      S::Module, "grid [, {iso=}]",          "Mesh",  "marching cubes: watertight, outward-oriented surface"},
  {"read_mesh",    S::Module, "path",                     "Mesh",  "read .stl or .obj"},
  {"make_mesh",    S::Module, "vertices (V,3), triangles (T,3)", "Mesh", "a mesh from arrays", true},
  {"triangle_count", S::Mesh, "",                         "integer", "number of triangles"},
  {"vertex_count", S::Mesh,   "",                         "integer", "number of vertices"},
  {"bounds",       S::Mesh,   "",                         "lo, hi", "bounding box corners"},
  {"info",         S::Mesh,   "",                         "table",  "volume, area, genus, watertight, shells, ... (fields below)"},
  {"write",        S::Mesh,   "path",                     "",       "write .stl (binary), .obj or .vtp"},
  {"vertices",     S::Mesh,   "",                         "ndarray (V,3) float64", "read-only zero-copy view of the vertex positions", true},
  {"triangles",    S::Mesh,   "",                         "ndarray (T,3) int32", "read-only zero-copy view of the vertex indices", true},
  // morphing
  {"morph",        S::Module, "a, b [, {frames=, res=, engine=, output=, ...}]", "MorphResult", "level-set morph of solid a into b; the frame records (fields below)"},
  {"write_frames", S::Module, "frames, path",             "",      "write frame records as .csv (%.17g) or .json"},
  // evaluation (the optimiser will take the same objectives)
  {"objective",    S::Module, "fn, names [, name]",       "Objective", "wrap fn(stl_path, work_dir) -> {name = value} as an evaluator"},
  {"evaluate",     S::Module, "objective, Mesh | path [, {work_dir=, seed=}]", "Evaluation", "evaluate one shape (fields below)"},
  {"geometric",    S::Module, "names [, {reference=, res=}]", "Objective", "geometric objectives: volume, area, compactness, sphericity, symmetric_difference, mean_distance"},
  {"command",      S::Module, "command, names [, {timeout=}]", "Objective", "a shell command run per shape ($1 = STL; prints name=value or writes results.json)"},
  {"openfoam",     S::Module, "case [, {re=, iterations=, mesh=, np=, ...}]", "Objective", "an OpenFOAM case: \"drag\" (cd) or \"film-cooling\" (eta, mdot; the shape is a hole through the plate, docs/FLOW.md)"},
  {"film_cooling_hole", S::Module, "shape [, {diameter=, inclination=, length=, pitch=, exit_only=}]", "Solid", "a parent hole of the film-cooling case: \"circle\", \"square\" or \"triangle\" of equal area"},
  {"film_cooling_region", S::Module, "[{diameter=, inclination=, length=, exit_fraction=}]", "Solid", "the film-cooling hole's morphed exit part (for morph and optimise 'region')"},
  {"optimise",     S::Module, "parents, objective, {output=, objectives=, frames=, ...}", "table", "micro-GA over the morph paths of a ring of parents (fields below)"},
  {"name",         S::Objective, "",                      "string", "the evaluator's identifier"},
  {"objective_names", S::Objective, "",                   "{string}", "the objective names it returns"},
  {"operations",   S::Module, "",                         "{string}", "names of the module's operations (this table)"},
};

// Operators on Solid: symbol in Lua and Python, and the operation it stands for.
struct OperatorDoc {
  std::string_view lua, python, meaning;
};
const OperatorDoc kOperators[] = {
  {"a + b", "a + b", "union"},
  {"a | b", "a | b", "union"},
  {"a * b", "a * b", "intersection"},
  {"a & b", "a & b", "intersection"},
  {"a - b", "a - b", "difference (a minus b)"},
};

using F = FieldType;
const FieldDoc kFrameFields[] = {
  {"index", F::Integer, "frame number, 0 = the source"},
  {"time", F::Number, "pseudo-time of the frame"},
  {"volume", F::Number, "volume of the extracted surface"},
  {"area", F::Number, "area of the extracted surface"},
  {"genus", F::Integer, "genus of the extracted surface"},
  {"watertight", F::Boolean, "the extracted surface is closed and manifold"},
  {"similarity", F::Number, "M of the seed's eq. (3)"},
  {"symmetric_difference", F::Number, "volume of (frame xor target)"},
  {"max_distance", F::Number, "largest distance of the frame's surface to the target, voxels"},
};

const FieldDoc kMorphFields[] = {
  {"converged", F::Boolean, "the last frame is within tolerance of the target"},
  {"final_time", F::Number, "pseudo-time of the last frame"},
  {"steps", F::Integer, "PDE time steps (0 for the arrival engine)"},
  {"voxel_size", F::Number, "voxel size the morph ran at"},
  {"note", F::String, "why it did not converge, if it did not"},
};

const FieldDoc kMeshInfoFields[] = {
  {"vertices", F::Integer, "vertex count"},
  {"triangles", F::Integer, "triangle count"},
  {"volume", F::Number, "signed volume (positive when outward-oriented)"},
  {"area", F::Number, "surface area"},
  {"genus", F::Integer, "genus (meaningful when watertight)"},
  {"watertight", F::Boolean, "no boundary or non-manifold edges"},
  {"oriented", F::Boolean, "consistently oriented"},
  {"shells", F::Integer, "edge-connected components"},
  {"boundary_edges", F::Integer, "edges with one triangle"},
  {"non_manifold_edges", F::Integer, "edges with three or more triangles"},
  {"degenerate_triangles", F::Integer, "zero-area triangles"},
  {"euler_characteristic", F::Integer, "V - E + F"},
};

const FieldDoc kEvaluationFields[] = {
  {"ok", F::Boolean, "the evaluation succeeded"},
  {"objectives", F::Table, "objective name -> value (Lua table, Python dict)"},
  {"reason", F::String, "why it failed (empty when ok)"},
  {"seconds", F::Number, "wall time"},
  {"work_dir", F::String, "the folder it ran in"},
};

const FieldDoc kOptimiseFields[] = {
  {"best_id", F::Integer, "store id of the best shape"},
  {"best", F::Number, "its value of objective 1"},
  {"best_stl", F::String, "its STL"},
  {"best_objectives", F::Table, "all its objective values (Lua table, Python dict)"},
  {"generations", F::Integer, "generations run (main phase and explorations)"},
  {"evaluations", F::Integer, "evaluations run by this call"},
  {"cache_hits", F::Integer, "frames served from the store"},
  {"pareto", F::List, "non-dominated shape ids (two objectives)"},
  {"stop_reason", F::String, "why it stopped"},
};

// Options of each operation that takes an option table (Lua) / keyword arguments (Python): the
// documentation, and what checkOptions accepts.
struct OptionDoc {
  std::string_view op, name, type, summary;
};
const OptionDoc kOptions[] = {
  {"voxelise", "res", "integer", "voxels across the bounding box (default 100)"},
  {"voxelise", "voxel", "number", "voxel size, world units (overrides res)"},
  {"voxelise", "band", "number", "narrow-band half-width, voxels (default 3)"},
  {"extract", "iso", "number", "iso value, world units (default 0)"},
  {"morph", "frames", "integer", "saved shapes K >= 2, including a and the final b (default 25)"},
  {"morph", "res", "integer", "voxels across the box of both shapes (default 100)"},
  {"morph", "voxel", "number", "voxel size (overrides res)"},
  {"morph", "band", "number", "narrow-band half-width, voxels"},
  {"morph", "engine", "string", "\"arrival\" (fast marching, default) or \"pde\" (WENO5 + TVD-RK)"},
  {"morph", "spacing", "string", "\"time\" (equal pseudo-time, default) or \"volume\""},
  {"morph", "tolerance", "number", "converged within this many voxels of b (default 0.5)"},
  {"morph", "max_time", "number", "pseudo-time limit"},
  {"morph", "max_steps", "integer", "PDE step limit"},
  {"morph", "scheme", "string", "PDE space scheme: \"weno5\" (default) or \"first\""},
  {"morph", "rk", "integer", "PDE time scheme: 3 (TVD-RK3), 2 or 1 (Euler)"},
  {"morph", "cfl", "number", "PDE CFL number (default 0.5)"},
  {"morph", "reinit_every", "integer", "PDE steps between re-initialisations (default 4)"},
  {"morph", "region", "Solid | string", "morph only inside this solid; a is kept outside it"},
  {"morph", "times", "list of numbers", "explicit frame times (ascending, first 0); overrides frames and spacing"},
  {"morph", "output", "string", "folder: frames/frame_NNN.stl and .vtp, morph.pvd, summary.json/.csv"},
  {"morph", "vdb", "boolean", "with output: also a .vdb level set per frame"},
  {"morph", "meshes", "boolean", "keep each frame's surface: record field mesh"},
  {"geometric", "reference", "string", "reference mesh for symmetric_difference and mean_distance"},
  {"geometric", "res", "integer", "lattice for symmetric_difference (default 128)"},
  {"command", "timeout", "number", "seconds per evaluation (default 3600)"},
  {"openfoam", "re", "number", "drag: Reynolds number on the reference length; film-cooling: mainstream Re on D (default 1e4)"},
  {"openfoam", "iterations", "integer", "solver iterations (drag 400, film-cooling 1000), doubled once when not converged"},
  {"openfoam", "average", "integer", "objectives averaged over the last N iterations"},
  {"openfoam", "np", "integer", "MPI ranks per evaluation (default 1)"},
  {"openfoam", "mesh", "string", "mesh preset: drag \"default\" or \"coarse\"; film-cooling \"tiny\", \"coarse\" (default) or \"fine\""},
  {"openfoam", "timeout", "number", "seconds per evaluation (default 3600)"},
  {"openfoam", "blowing_ratio", "number", "film-cooling: plenum total pressure for this blowing ratio (estimate)"},
  {"openfoam", "plenum_pressure", "number", "film-cooling: plenum total pressure, Pa (default 13.44e5)"},
  {"openfoam", "diameter", "number", "film-cooling: hole diameter D, m (default 1e-3)"},
  {"openfoam", "inclination", "number", "film-cooling: hole axis to the plate, degrees (default 35)"},
  {"openfoam", "length", "number", "film-cooling: hole length L/D (default 3.5)"},
  {"openfoam", "pitch", "number", "film-cooling: pitch P/D (default 3)"},
  {"film_cooling_hole", "diameter", "number", "hole diameter D, m (default 1e-3)"},
  {"film_cooling_hole", "inclination", "number", "hole axis to the plate, degrees (default 35)"},
  {"film_cooling_hole", "length", "number", "hole length L/D (default 3.5)"},
  {"film_cooling_hole", "pitch", "number", "pitch P/D (default 3)"},
  {"film_cooling_hole", "exit_only", "boolean", "the shape in the exit part only, round below (default true)"},
  {"film_cooling_region", "diameter", "number", "hole diameter D, m (default 1e-3)"},
  {"film_cooling_region", "inclination", "number", "hole axis to the plate, degrees (default 35)"},
  {"film_cooling_region", "length", "number", "hole length L/D (default 3.5)"},
  {"film_cooling_region", "exit_fraction", "number", "the exit part's share of the plate thickness (default 0.5)"},
  {"optimise", "output", "string", "run folder (store.sqlite, paths/, evals/); a run there is resumed"},
  {"optimise", "objectives", "string", "\"name[:min|max][,name2[:min|max]]\" (default: the objective's first name, min)"},
  {"optimise", "frames", "integer", "frames per morph path (default 25)"},
  {"optimise", "res", "integer", "morph lattice: voxels across the box (default 60)"},
  {"optimise", "voxel", "number", "morph voxel size (overrides res)"},
  {"optimise", "band", "number", "narrow-band half-width, voxels"},
  {"optimise", "engine", "string", "morph engine: \"arrival\" or \"pde\""},
  {"optimise", "threshold", "number", "converged when std/|mean| of objective 1 is below (default 0.02)"},
  {"optimise", "max_generations", "integer", "generations per phase (default 10)"},
  {"optimise", "explore", "integer", "exploration rounds after convergence (default 5)"},
  {"optimise", "seed", "integer", "run seed (default 1)"},
  {"optimise", "workers", "integer", "evaluations at once (default 1; script objectives run one at a time)"},
  {"optimise", "mutate", "number", "probability of moving a path's target before morphing (default 0)"},
  {"optimise", "region", "Solid | string", "morph only inside this solid (e.g. lm.film_cooling_region())"},
  {"optimise", "refine", "number", "insert frames between neighbours whose objective differs by more (0: off)"},
  {"evaluate", "work_dir", "string", "folder to evaluate in (default: a fresh temporary folder)"},
  {"evaluate", "seed", "integer", "seed passed to the evaluator (default 0)"},
};
// clang-format on

const char* typeName(FieldType t) {
  switch (t) {
    case F::Integer: return "integer";
    case F::Number: return "number";
    case F::Boolean: return "boolean";
    case F::String: return "string";
    case F::Table: return "table of numbers";
    case F::List: return "list";
  }
  return "";
}

std::string cell(std::string_view s) {
  std::string r;
  for (char c : s) {
    if (c == '|') r += "\\|";
    else r += c;
  }
  return r;
}

void fieldTable(std::string& md, const char* title, std::span<const FieldDoc> fields) {
  md += "\n### " + std::string(title) + "\n\n| field | type | meaning |\n|---|---|---|\n";
  for (const auto& f : fields)
    md += "| `" + std::string(f.name) + "` | " + typeName(f.type) + " | " + cell(f.summary) + " |\n";
}

}  // namespace

// --- option value access ---

const OptionValue* find(const Options& o, const char* name) {
  auto it = o.find(name);
  return it == o.end() ? nullptr : &it->second;
}

double number(const Options& o, std::string_view op, const char* name, double def) {
  const OptionValue* v = find(o, name);
  if (!v) return def;
  if (auto* d = std::get_if<double>(v)) {
    if (!std::isfinite(*d)) throw Error(std::string(op), std::string("option '") + name + "' must be finite");
    return *d;
  }
  throw Error(std::string(op), std::string("option '") + name + "' must be a number");
}

long integer(const Options& o, std::string_view op, const char* name, long def, long lo, long hi) {
  const OptionValue* v = find(o, name);
  if (!v) return def;
  const double d = number(o, op, name, 0);
  if (d != std::floor(d) || d < double(lo) || d > double(hi))
    throw Error(std::string(op), std::string("option '") + name + "' must be an integer in [" + std::to_string(lo) +
                                     ", " + std::to_string(hi) + "], got " + nlohmann::json(d).dump());
  return long(d);
}

bool boolean(const Options& o, std::string_view op, const char* name, bool def) {
  const OptionValue* v = find(o, name);
  if (!v) return def;
  if (auto* b = std::get_if<bool>(v)) return *b;
  throw Error(std::string(op), std::string("option '") + name + "' must be a boolean");
}

std::string string(const Options& o, std::string_view op, const char* name, const std::string& def) {
  const OptionValue* v = find(o, name);
  if (!v) return def;
  if (auto* s = std::get_if<std::string>(v)) return *s;
  throw Error(std::string(op), std::string("option '") + name + "' must be a string");
}

std::string choice(const Options& o, std::string_view op, const char* name, const std::string& def,
                   std::initializer_list<const char*> allowed) {
  const std::string s = string(o, op, name, def);
  std::string list;
  for (const char* a : allowed) {
    if (s == a) return s;
    list += (list.empty() ? "\"" : ", \"") + std::string(a) + "\"";
  }
  throw Error(std::string(op), std::string("option '") + name + "' is \"" + s + "\"; use " + list);
}

namespace {

std::string frameName(int n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%03d.stl", n);
  return buf;
}

}  // namespace

std::span<const Operation> operations() { return kOperations; }
std::span<const FieldDoc> frameFields() { return kFrameFields; }
std::span<const FieldDoc> morphFields() { return kMorphFields; }
std::span<const FieldDoc> meshInfoFields() { return kMeshInfoFields; }
std::span<const FieldDoc> evaluationFields() { return kEvaluationFields; }
std::span<const FieldDoc> optimiseFields() { return kOptimiseFields; }

const char* scopeName(Scope s) {
  switch (s) {
    case S::Module: return "lm";
    case S::Solid: return "Solid";
    case S::Grid: return "Grid";
    case S::Mesh: return "Mesh";
    case S::Objective: return "Objective";
  }
  return "";
}

std::string referenceMarkdown() {
  std::string md;
  md += "### Operations\n\n";
  md += "Module functions are `lm.NAME(...)` in both languages; methods are `obj:NAME(...)` in Lua and "
        "`obj.NAME(...)` in Python. *Python only* marks numpy conveniences.\n\n";
  md += "| name | on | arguments | returns | what |\n|---|---|---|---|---|\n";
  for (const auto& op : kOperations) {
    md += "| `" + std::string(op.name) + "` | " + scopeName(op.scope) + " | " + cell(op.args) + " | " +
          cell(op.returns) + " | " + cell(op.summary) + (op.pythonOnly ? " *(Python only)*" : "") + " |\n";
  }
  md += "\n### Operators on Solid\n\n| Lua | Python | meaning |\n|---|---|---|\n";
  for (const auto& o : kOperators)
    md += "| `" + cell(o.lua) + "` | `" + cell(o.python) + "` | " + std::string(o.meaning) + " |\n";
  md += "\n### Options\n\nLua passes them as a table (`{frames = 5}`), Python as keyword arguments "
        "(`frames=5`) or a dict.\n\n| operation | option | type | meaning |\n|---|---|---|---|\n";
  for (const auto& o : kOptions)
    md += "| " + std::string(o.op) + " | `" + std::string(o.name) + "` | " + cell(o.type) + " | " + cell(o.summary) +
          " |\n";
  fieldTable(md, "Frame record fields (each element of a morph result)", kFrameFields);
  fieldTable(md, "Morph result fields (besides its frames)", kMorphFields);
  fieldTable(md, "Mesh info fields", kMeshInfoFields);
  fieldTable(md, "Evaluation fields", kEvaluationFields);
  fieldTable(md, "Optimise result fields", kOptimiseFields);
  return md;
}

void checkOptions(std::string_view op, const Options& opts) {
  std::vector<std::string_view> known;
  for (const auto& o : kOptions)
    if (o.op == op) known.push_back(o.name);
  for (const auto& [name, v] : opts) {
    (void)v;
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    std::string list;
    for (auto k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    throw Error(std::string(op), "unknown option '" + name + "'" +
                                     (list.empty() ? "; it takes none" : "; it takes " + list));
  }
}

LatticeOptions latticeOptions(const Options& opts, std::string_view op) {
  LatticeOptions l;
  if (find(opts, "voxel") && find(opts, "res"))
    throw Error(std::string(op), "give either 'res' or 'voxel', not both");
  l.resolution = int(integer(opts, op, "res", kDefaultResolution, 2, 1 << 20));
  l.voxel = number(opts, op, "voxel", 0);
  if (find(opts, "voxel") && !(l.voxel > 0)) throw Error(std::string(op), "option 'voxel' must be positive");
  l.bandwidth = float(number(opts, op, "band", kDefaultBandwidth));
  if (!(l.bandwidth >= 1 && l.bandwidth <= 64)) throw Error(std::string(op), "option 'band' must be in [1, 64]");
  return l;
}

MorphRequest morphRequest(const Options& opts) {
  const std::string_view op = "morph";
  checkOptions(op, opts);
  MorphRequest r;
  MorphOptions& m = r.options;
  m.lattice = latticeOptions(opts, op);
  m.frames = int(integer(opts, op, "frames", m.frames, 2, 100000));
  m.engine = choice(opts, op, "engine", "arrival", {"arrival", "pde"}) == "pde" ? MorphEngine::Pde : MorphEngine::Arrival;
  m.spacing = choice(opts, op, "spacing", "time", {"time", "volume"}) == "volume" ? FrameSpacing::Volume : FrameSpacing::Time;
  m.tolerance = number(opts, op, "tolerance", m.tolerance);
  if (!(m.tolerance > 0)) throw Error(std::string(op), "option 'tolerance' must be positive");
  m.maxTime = number(opts, op, "max_time", m.maxTime);
  if (!(m.maxTime > 0)) throw Error(std::string(op), "option 'max_time' must be positive");
  m.maxSteps = int(integer(opts, op, "max_steps", m.maxSteps, 1, 1L << 30));
  m.pde.space = choice(opts, op, "scheme", "weno5", {"weno5", "first"}) == "first" ? SpatialScheme::FirstOrder
                                                                                 : SpatialScheme::Weno5;
  const long rk = integer(opts, op, "rk", 3, 1, 3);
  m.pde.time = rk == 3 ? TimeScheme::Rk3 : (rk == 2 ? TimeScheme::Rk2 : TimeScheme::Euler);
  m.pde.cfl = number(opts, op, "cfl", m.pde.cfl);
  if (!(m.pde.cfl >= 1e-3 && m.pde.cfl <= 1)) throw Error(std::string(op), "option 'cfl' must be in [0.001, 1]");
  m.pde.reinitEvery = int(integer(opts, op, "reinit_every", m.pde.reinitEvery, 1, 1000));
  if (const OptionValue* v = find(opts, "region")) {
    if (auto* s = std::get_if<Solid>(v)) m.region = *s;
    else if (auto* t = std::get_if<std::string>(v)) m.region = loadSolid(*t);
    else throw Error(std::string(op), "option 'region' must be a solid or a spec");
  }
  if (const OptionValue* v = find(opts, "times")) {
    auto* t = std::get_if<std::vector<double>>(v);
    if (!t) throw Error(std::string(op), "option 'times' must be a list of numbers");
    if (t->size() < 2 || (*t)[0] != 0) throw Error(std::string(op), "option 'times' needs at least 2 times, the first 0");
    for (size_t i = 1; i < t->size(); ++i)
      if (!((*t)[i] > (*t)[i - 1]) || !std::isfinite((*t)[i]))
        throw Error(std::string(op), "option 'times' must be finite and strictly ascending");
    m.frameTimes = *t;
  }
  r.output = string(opts, op, "output", "");
  r.vdb = boolean(opts, op, "vdb", false);
  if (r.vdb && r.output.empty()) throw Error(std::string(op), "option 'vdb' needs 'output' (a folder)");
  r.keepMeshes = boolean(opts, op, "meshes", false);
  return r;
}

MorphRun runMorph(const Solid& a, const Solid& b, const MorphRequest& req, const ProgressFn& progress) {
  MorphRun run;
  if (!req.output.empty()) {
    MorphOutput out;
    out.dir = req.output;
    out.vdb = req.vdb;
    out.sourceName = a.describe();
    out.targetName = b.describe();
    run.result = morphToFolder(a, b, req.options, out, progress);
    if (req.keepMeshes)
      for (const FrameRecord& f : run.result.frames)
        run.meshes.push_back(std::make_shared<TriMesh>(readStl((fs::path(req.output) / "frames" / frameName(f.index)).string())));
    return run;
  }
  run.result = morph(
      a, b, req.options,
      [&](const SdfGrid& frame, FrameRecord& rec) {
        auto m = std::make_shared<TriMesh>(extractSurface(frame));
        const MeshStats s = analyse(*m);
        rec.volume = s.volume;
        rec.area = s.area;
        rec.genus = s.genus;
        rec.watertight = s.watertight();
        if (req.keepMeshes) run.meshes.push_back(std::move(m));
      },
      progress);
  return run;
}

double frameValue(const FrameRecord& r, std::string_view f) {
  if (f == "index") return r.index;
  if (f == "time") return r.time;
  if (f == "volume") return r.volume;
  if (f == "area") return r.area;
  if (f == "genus") return double(r.genus);
  if (f == "watertight") return r.watertight ? 1 : 0;
  if (f == "similarity") return r.similarity;
  if (f == "symmetric_difference") return r.symmetricDifference;
  if (f == "max_distance") return r.maxDistanceVoxels;
  throw Error("frame record", "no field '" + std::string(f) + "'");
}

void setFrameValue(FrameRecord& r, std::string_view f, double v) {
  if (f == "index") r.index = int(v);
  else if (f == "time") r.time = v;
  else if (f == "volume") r.volume = v;
  else if (f == "area") r.area = v;
  else if (f == "genus") r.genus = int64_t(v);
  else if (f == "watertight") r.watertight = v != 0;
  else if (f == "similarity") r.similarity = v;
  else if (f == "symmetric_difference") r.symmetricDifference = v;
  else if (f == "max_distance") r.maxDistanceVoxels = v;
  else throw Error("frame record", "no field '" + std::string(f) + "'");
}

double meshInfoValue(const MeshStats& s, std::string_view f) {
  if (f == "vertices") return double(s.vertices);
  if (f == "triangles") return double(s.triangles);
  if (f == "volume") return s.volume;
  if (f == "area") return s.area;
  if (f == "genus") return double(s.genus);
  if (f == "watertight") return s.watertight() ? 1 : 0;
  if (f == "oriented") return s.oriented() ? 1 : 0;
  if (f == "shells") return double(s.shells);
  if (f == "boundary_edges") return double(s.boundaryEdges);
  if (f == "non_manifold_edges") return double(s.nonManifoldEdges);
  if (f == "degenerate_triangles") return double(s.degenerateTriangles);
  if (f == "euler_characteristic") return double(s.eulerCharacteristic);
  throw Error("mesh info", "no field '" + std::string(f) + "'");
}

static std::string lowerExtension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

void writeFrames(const std::string& path, const std::vector<FrameRecord>& frames) {
  const std::string e = lowerExtension(path);
  std::string text;
  if (e == ".csv") {
    for (const auto& f : kFrameFields) text += (text.empty() ? "" : ",") + std::string(f.name);
    text += "\n";
    char buf[64];
    for (const FrameRecord& r : frames) {
      bool first = true;
      for (const auto& f : kFrameFields) {
        const double v = frameValue(r, f.name);
        if (f.type == F::Number) std::snprintf(buf, sizeof buf, "%.17g", v);
        else std::snprintf(buf, sizeof buf, "%lld", (long long)v);
        text += (first ? "" : ",") + std::string(buf);
        first = false;
      }
      text += "\n";
    }
  } else if (e == ".json") {
    nlohmann::json j = nlohmann::json::array();
    for (const FrameRecord& r : frames) {
      nlohmann::json o;
      for (const auto& f : kFrameFields) {
        const double v = frameValue(r, f.name);
        if (f.type == F::Integer) o[std::string(f.name)] = (long long)v;
        else if (f.type == F::Boolean) o[std::string(f.name)] = v != 0;
        else o[std::string(f.name)] = v;
      }
      j.push_back(o);
    }
    text = j.dump(2) + "\n";
  } else {
    throw Error(path, "unknown frames format '" + e + "'; use .csv or .json");
  }
  writeStreamAtomically(path, [&](std::ostream& o) { o << text; });
}

Solid loadSolid(const std::string& input) {
  if (isSolidSpec(input)) return parseSolidSpec(input);
  return Solid::mesh(readMesh(input), input);
}

void writeGrid(const std::string& path, const SdfGrid& grid) {
  const std::string e = lowerExtension(path);
  if (e == ".vdb") return writeVdb(path, grid);
  if (e == ".vti") return writeVti(path, grid);
  throw Error(path, "unknown grid format '" + e + "'; use .vdb or .vti");
}

void writeSurface(const std::string& path, const TriMesh& mesh) {
  const std::string e = lowerExtension(path);
  if (e == ".vtp") return writeVtp(path, mesh);
  if (e == ".stl" || e == ".obj") return writeMesh(path, mesh);
  throw Error(path, "unknown surface format '" + e + "'; use .stl, .obj or .vtp");
}

SdfGrid readGrid(const std::string& path) {
  const std::string e = lowerExtension(path);
  if (e != ".vdb") throw Error(path, "unknown grid format '" + e + "'; read_grid reads .vdb");
  return readVdb(path);
}

FunctionEvaluator::FunctionEvaluator(std::string name, std::vector<std::string> objectives, Call call)
    : name_(std::move(name)), objectives_(std::move(objectives)), call_(std::move(call)) {
  if (objectives_.empty()) throw Error("objective", "give at least one objective name");
  std::set<std::string> seen;
  for (const auto& n : objectives_)
    if (n.empty() || !seen.insert(n).second) throw Error("objective", "objective names must be distinct and non-empty");
}

Evaluation FunctionEvaluator::evaluate(const std::string& stlPath, const std::string& workDir, uint64_t) {
  Evaluation e;
  e.workDir = workDir;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    std::map<std::string, double> values = call_(stlPath, workDir);
    std::string missing;
    for (const auto& n : objectives_) {
      auto it = values.find(n);
      if (it == values.end()) missing += (missing.empty() ? "" : ", ") + n;
      else e.objectives[n] = it->second;
    }
    if (!missing.empty()) {
      e.objectives.clear();
      e.reason = "the objective function returned no value for " + missing;
    } else {
      e.status = Evaluation::Status::Done;
    }
  } catch (const std::exception& x) {
    e.objectives.clear();
    e.reason = x.what();
  }
  e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return e;
}

Evaluation evaluateShape(Evaluator& ev, const TriMesh* mesh, const std::string& stlPath, std::string workDir,
                         uint64_t seed) {
  if (workDir.empty()) {
    std::string tmpl = (fs::temp_directory_path() / "levelmorph-eval-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw Error("evaluate", "cannot create a temporary work folder");
    workDir = tmpl;
  } else {
    std::error_code ec;
    fs::create_directories(workDir, ec);
    if (ec) throw Error(workDir, "cannot create the work folder: " + ec.message());
  }
  std::string stl = stlPath;
  if (mesh) {
    stl = (fs::path(workDir) / "shape.stl").string();
    writeStl(stl, *mesh);
  } else if (!fs::exists(stl)) {
    throw Error(stl, "no such file");
  }
  return ev.evaluate(stl, workDir, seed);
}

namespace {

// Builds the evaluator of `op` ("geometric", "command") with objectives `names` through the one factory;
// its errors, named by spec field, become errors of `op` naming the scripting option (the lattice is 'res';
// the names and the command are arguments, whose errors quote them).
std::shared_ptr<Evaluator> buildEvaluator(const std::string& op, EvaluatorSpec spec,
                                          const std::vector<std::string>& names) {
  spec.kind = op;
  for (const auto& n : names) spec.objectives.push_back({n, false});  // none: the kind's default
  static const std::map<std::string, std::string> options = {{"resolution", "option 'res': "},
                                                             {"reference", "option 'reference': "},
                                                             {"timeout_seconds", "option 'timeout': "},
                                                             {"objectives", ""},
                                                             {"command", ""}};
  try {
    return makeEvaluator(spec);
  } catch (const Error& e) {
    const auto it = options.find(e.source());
    if (it == options.end()) throw;
    throw Error(op, it->second + e.problem());
  }
}

}  // namespace

std::shared_ptr<Evaluator> geometricObjective(const std::vector<std::string>& names, const Options& opts) {
  checkOptions("geometric", opts);
  EvaluatorSpec spec;
  spec.geometric.reference = string(opts, "geometric", "reference", "");
  spec.geometric.resolution = int(integer(opts, "geometric", "res", spec.geometric.resolution, 8, 4096));
  return buildEvaluator("geometric", spec, names);
}

std::shared_ptr<Evaluator> commandObjective(const std::string& command, const std::vector<std::string>& names,
                                            const Options& opts) {
  checkOptions("command", opts);
  if (command.empty()) throw Error("command", "give the command to run");
  EvaluatorSpec spec;
  spec.command.command = command;
  spec.command.timeoutSeconds = number(opts, "command", "timeout", spec.command.timeoutSeconds);
  return buildEvaluator("command", spec, names);
}

OptimiseRun runOptimise(const std::vector<Solid>& parents, const std::vector<std::string>& sources,
                        const std::shared_ptr<Evaluator>& evaluator, const Options& opts) {
  const std::string_view op = "optimise";
  checkOptions(op, opts);
  if (parents.size() < 2) throw Error("optimise", "give at least two parent shapes (the paper uses three)");
  OptimizeOptions o;
  o.runDir = string(opts, op, "output", "");
  if (o.runDir.empty()) throw Error("optimise", "option 'output' (the run folder) is required");
  for (size_t i = 0; i < parents.size(); ++i) o.parents.push_back({i < sources.size() ? sources[i] : parents[i].describe(), parents[i]});
  std::string spec = string(opts, op, "objectives", "");
  if (spec.empty()) {
    const auto names = evaluator->objectiveNames();
    if (names.empty()) throw Error("optimise", "option 'objectives' is required for this objective");
    spec = names[0];
  }
  try {
    o.objectives = parseObjectiveList(spec);
  } catch (const Error& e) {
    throw Error("optimise", "option 'objectives': " + e.problem());
  }
  if (o.objectives.size() > 2) throw Error("optimise", "at most two objectives");
  o.morph.lattice.resolution = 60;
  if (find(opts, "res") || find(opts, "voxel") || find(opts, "band")) o.morph.lattice = latticeOptions(opts, op);
  o.morph.frames = int(integer(opts, op, "frames", o.morph.frames, 3, 10000));
  o.morph.engine = choice(opts, op, "engine", "arrival", {"arrival", "pde"}) == "pde" ? MorphEngine::Pde : MorphEngine::Arrival;
  o.cvThreshold = number(opts, op, "threshold", o.cvThreshold);
  if (!(o.cvThreshold > 0)) throw Error("optimise", "option 'threshold' must be positive");
  o.maxGenerations = int(integer(opts, op, "max_generations", o.maxGenerations, 1, 1000));
  o.exploreRounds = int(integer(opts, op, "explore", o.exploreRounds, 0, 1000));
  o.seed = uint64_t(integer(opts, op, "seed", long(o.seed), 0, 1L << 52));
  o.mutation.rate = number(opts, op, "mutate", 0);
  if (!(o.mutation.rate >= 0 && o.mutation.rate <= 1)) throw Error("optimise", "option 'mutate' must be in [0, 1]");
  if (const OptionValue* v = find(opts, "region")) {
    if (auto* r = std::get_if<Solid>(v)) o.morph.region = *r;
    else if (auto* t = std::get_if<std::string>(v)) o.morph.region = loadSolid(*t);
    else throw Error("optimise", "option 'region' must be a solid or a spec");
  }
  o.refineDelta = number(opts, op, "refine", 0);
  if (!(o.refineDelta >= 0)) throw Error("optimise", "option 'refine' must be non-negative");
  const int workers = int(integer(opts, op, "workers", 1, 1, 4096));

  auto executor = makeLocalExecutor(evaluator, workers);
  OptimiseRun run;
  run.result = optimize(o, *evaluator, *executor);
  EvalStore store((fs::path(o.runDir) / "store.sqlite").string());
  if (auto best = store.get(run.result.bestId)) {
    run.bestStl = best->lineage.stl;
    run.bestObjectives = best->objectives;
  }
  return run;
}

}  // namespace lm::api
