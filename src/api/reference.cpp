// The scripting API's reference (include/levelmorph/api.h): the operations, options and record fields, which
// docs/SCRIPTING.md embeds and checkOptions enforces. Both bindings read these tables, so neither can offer a
// name or an option the other lacks.
#include <algorithm>
#include <span>
#include <string>

#include "levelmorph/api.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluator_spec.h"

namespace lm::api {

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
  {"voxelize",     S::Module, "solid | Mesh [, {res=, voxel=, band=, anchor=}]", "Grid", "rasterise to a narrow-band signed distance grid"},
  {"voxelise",     S::Module, "as voxelize",              "Grid", "the same as voxelize (the spelling of earlier scripts)"},
  {"read_grid",    S::Module, "path",                     "Grid", "read a level set: .vdb (OpenVDB) or .vti (as Grid write writes it)"},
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
  {"evaluate",     S::Module, "objective, Mesh | path [, {work_dir=, seed=, start_from=}]", "Evaluation", "evaluate one shape (fields below)"},
  {"geometric",    S::Module, "names [, {reference=, res=}]", "Objective", "geometric objectives: volume, area, compactness, sphericity, symmetric_difference, mean_distance"},
  {"command",      S::Module, "command, names [, {timeout=}]", "Objective", "a shell command run per shape ($1 = STL; prints name=value or writes results.json)"},
  {"openfoam",     S::Module, "case [, {re=, iterations=, mesh=, np=, ...}]", "Objective", "an OpenFOAM case: \"drag\" (cd) or \"film-cooling\" (eta, mdot; the shape is a hole through the plate, docs/FLOW.md)"},
  {"film_cooling_hole", S::Module, "shape [, {diameter=, inclination=, length=, pitch=, exit_only=}]", "Solid", "a parent hole of the film-cooling case: \"circle\", \"square\" or \"triangle\" of equal area"},
  {"film_cooling_region", S::Module, "[{diameter=, inclination=, length=, exit_fraction=}]", "Solid", "the film-cooling hole's morphed exit part (for morph and optimize 'region')"},
  {"optimize",     S::Module, "parents, objective, {output=, objectives=, frames=, ...}", "table", "micro-GA over the morph paths of a ring of parents (fields below)"},
  {"optimise",     S::Module, "as optimize",              "table", "the same as optimize (the spelling of earlier scripts)"},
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
const FieldDoc kMorphFields[] = {
  {"converged", F::Boolean, "the last frame is within tolerance of the target"},
  {"final_time", F::Number, "pseudo-time of the last frame"},
  {"steps", F::Integer, "PDE time steps (0 for the arrival engine)"},
  {"voxel_size", F::Number, "voxel size the morph ran at"},
  {"note", F::String, "why it did not converge, if it did not"},
};

const FieldDoc kEvaluationFields[] = {
  {"ok", F::Boolean, "the evaluation succeeded"},
  {"objectives", F::Table, "objective name -> value (Lua table, Python dict)"},
  {"reason", F::String, "why it failed (empty when ok)"},
  {"seconds", F::Number, "wall time"},
  {"work_dir", F::String, "the folder it ran in (empty: a temporary one, removed)"},
  {"started_from", F::String, "warm start: the solution it started from (empty: cold)"},
};

const FieldDoc kOptimizeFields[] = {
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
// From the evaluators' constants, so the reference cannot fall behind them (it once said 4 % for film
// cooling's eta where the constant was 7.1 %). Defined before kOptions, so built before it.
const std::string kTieSummary =
    "objective differences below this fraction are ties (default: objective 1's measured repeatability: " +
    measuredRepeatabilities() + ")";
const OptionDoc kOptions[] = {
  {"voxelize", "res", "integer", "voxels across the bounding box (default 100)"},
  {"voxelize", "voxel", "number", "voxel size, world units (overrides res)"},
  {"voxelize", "band", "number", "narrow-band half-width, voxels (default 3)"},
  {"voxelize", "anchor", "list of numbers", "{x, y, z}: the lattice holds this world point as a sample (default: centred on the shape; for sub-voxel repeatability studies)"},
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
  {"openfoam", "stop_when_converged", "boolean", "drag: stop once Cd has converged, past the floor (default true; false: run to iterations)"},
  {"openfoam", "min_iterations", "integer", "the floor before a run may stop on convergence (drag 300 from uniform fields; film-cooling 300)"},
  {"openfoam", "warm_min_iterations", "integer", "the floor of a warm start (drag default 100, film-cooling 200)"},
  {"openfoam", "warm_start", "boolean", "start from a nearby shape's solution when given one (default true; false: always cold)"},
  {"openfoam", "placements", "integer", "drag: Cd is the mean over this many placements of the flow mesh, 1/N of a surface cell apart, none half a cell from the plain case (default 1)"},
  {"openfoam", "np", "integer", "MPI ranks per evaluation (default 1)"},
  {"openfoam", "simplec", "boolean", "SIMPLEC (default true) or SIMPLE with under-relaxation (false: the cases before 2026-12-24)"},
  {"openfoam", "mesh", "string", "mesh preset: drag \"coarse\", \"default\" or \"fine\"; film-cooling \"tiny\", \"coarse\" (default), \"medium\" or \"fine\""},
  {"openfoam", "timeout", "number", "seconds per evaluation (default 3600)"},
  {"openfoam", "blowing_ratio", "number", "film-cooling: run at this blowing ratio (plenum pressure corrected to it)"},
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
  {"optimize", "output", "string", "run folder (store.sqlite, paths/, evals/); a run there is resumed"},
  {"optimize", "objectives", "string", "\"name[:min|max][,name2[:min|max]]\" (default: the objective's first name, min)"},
  {"optimize", "frames", "integer", "frames per morph path (default 25)"},
  {"optimize", "res", "integer", "morph lattice: voxels across the box (default 60)"},
  {"optimize", "voxel", "number", "morph voxel size (overrides res)"},
  {"optimize", "band", "number", "narrow-band half-width, voxels"},
  {"optimize", "engine", "string", "morph engine: \"arrival\" or \"pde\""},
  {"optimize", "threshold", "number", "converged when std/|mean| of objective 1 is below (default 0.02)"},
  {"optimize", "max_generations", "integer", "generations per phase (default 10)"},
  {"optimize", "explore", "integer", "exploration rounds after convergence (default 5)"},
  {"optimize", "seed", "integer", "run seed (default 1)"},
  {"optimize", "tie_tolerance", "number", kTieSummary},
  {"optimize", "workers", "integer", "evaluations at once (default 1; script objectives run one at a time)"},
  {"optimize", "mutate", "number", "probability of moving a path's target before morphing (default 0)"},
  {"optimize", "region", "Solid | string", "morph only inside this solid (e.g. lm.film_cooling_region())"},
  {"optimize", "refine", "number", "insert frames between neighbours whose objective differs by more (0: off)"},
  {"evaluate", "work_dir", "string", "folder to evaluate in, kept (default: a temporary folder, removed afterwards)"},
  {"evaluate", "seed", "integer", "seed passed to the evaluator (default 0)"},
  {"evaluate", "start_from", "string", "warm start: the work_dir of an evaluated nearby shape, only read (the OpenFOAM cases map its solution)"},
};

// Other names scripts call an operation by: the British spellings earlier scripts use. The operation's
// own name is the one the command line, the C++ API and the documentation use.
struct Alias {
  std::string_view alias, name;
};
const Alias kAliases[] = {{"voxelise", "voxelize"}, {"optimise", "optimize"}};

// The fields the core names in its errors (lm::Error's source) that an option of the scripts sets, and
// that option: what the command line's flag tables are to its flags. The evaluator's fields are named by
// the operations that take them (asOption in flow.cpp).
struct FieldOption {
  std::string_view field, option;
};
const FieldOption kFieldOptions[] = {
  {"resolution", "res"}, {"voxel", "voxel"}, {"band", "band"}, {"anchor", "anchor"},
  {"frames", "frames"}, {"tolerance", "tolerance"}, {"max_time", "max_time"}, {"max_steps", "max_steps"},
  {"cfl", "cfl"}, {"reinit_every", "reinit_every"}, {"output.dir", "output"},
  {"run_dir", "output"}, {"objectives", "objectives"}, {"threshold", "threshold"},
  {"max_generations", "max_generations"},
};
// clang-format on

// The operation `op` stands for: itself, or the one it is an alias of.
std::string_view canonical(std::string_view op) {
  for (const auto& a : kAliases)
    if (a.alias == op) return a.name;
  return op;
}

const char* typeName(FieldType t) {
  switch (t) {
    case F::Integer:
      return "integer";
    case F::Number:
      return "number";
    case F::Boolean:
      return "boolean";
    case F::String:
      return "string";
    case F::Table:
      return "table of numbers";
    case F::List:
      return "list";
  }
  return "";
}

std::string cell(std::string_view s) {
  std::string r;
  for (char c : s) {
    if (c == '|')
      r += "\\|";
    else
      r += c;
  }
  return r;
}

void fieldTable(std::string& md, const char* title, std::span<const FieldDoc> fields) {
  md += "\n### " + std::string(title) + "\n\n| field | type | meaning |\n|---|---|---|\n";
  for (const auto& f : fields)
    md += "| `" + std::string(f.name) + "` | " + typeName(f.type) + " | " + cell(f.summary) + " |\n";
}

}  // namespace

std::span<const Operation> operations() { return kOperations; }
std::span<const FieldDoc> morphFields() { return kMorphFields; }
std::span<const FieldDoc> evaluationFields() { return kEvaluationFields; }
std::span<const FieldDoc> optimizeFields() { return kOptimizeFields; }

const char* scopeName(Scope s) {
  switch (s) {
    case S::Module:
      return "lm";
    case S::Solid:
      return "Solid";
    case S::Grid:
      return "Grid";
    case S::Mesh:
      return "Mesh";
    case S::Objective:
      return "Objective";
  }
  return "";
}

std::string referenceMarkdown() {
  std::string md;
  md += "### Operations\n\n";
  md +=
      "Module functions are `lm.NAME(...)` in both languages; methods are `obj:NAME(...)` in Lua and "
      "`obj.NAME(...)` in Python. *Python only* marks numpy conveniences.\n\n";
  md += "| name | on | arguments | returns | what |\n|---|---|---|---|---|\n";
  for (const auto& op : kOperations) {
    md += "| `" + std::string(op.name) + "` | " + scopeName(op.scope) + " | " + cell(op.args) + " | " +
          cell(op.returns) + " | " + cell(op.summary) + (op.pythonOnly ? " *(Python only)*" : "") + " |\n";
  }
  md += "\n### Operators on Solid\n\n| Lua | Python | meaning |\n|---|---|---|\n";
  for (const auto& o : kOperators)
    md += "| `" + cell(o.lua) + "` | `" + cell(o.python) + "` | " + std::string(o.meaning) + " |\n";
  md +=
      "\n### Options\n\nLua passes them as a table (`{frames = 5}`), Python as keyword arguments "
      "(`frames=5`) or a dict.\n\n| operation | option | type | meaning |\n|---|---|---|---|\n";
  for (const auto& o : kOptions)
    md += "| " + std::string(o.op) + " | `" + std::string(o.name) + "` | " + cell(o.type) + " | " + cell(o.summary) +
          " |\n";
  fieldTable(md, "Frame record fields (each element of a morph result)", frameFields());
  fieldTable(md, "Morph result fields (besides its frames)", kMorphFields);
  fieldTable(md, "Mesh info fields", meshInfoFields());  // morph.cpp
  fieldTable(md, "Evaluation fields", kEvaluationFields);
  fieldTable(md, "Optimize result fields", kOptimizeFields);
  return md;
}

void checkOptions(std::string_view op, const Options& opts) {
  std::vector<std::string_view> known;
  for (const auto& o : kOptions)
    if (o.op == canonical(op)) known.push_back(o.name);
  for (const auto& [name, v] : opts) {
    (void)v;
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    std::string list;
    for (auto k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    throw Error(std::string(op),
                "unknown option '" + name + "'" + (list.empty() ? "; it takes none" : "; it takes " + list));
  }
}

std::string_view optionOfField(std::string_view field) {
  for (const auto& f : kFieldOptions)
    if (f.field == field) return f.option;
  return {};
}

std::string scriptMessage(const Error& e, std::string_view assign) {
  const std::string_view option = optionOfField(e.source());
  if (option.empty()) return e.what();
  return std::string(option) + std::string(assign) + ": " + e.problem();
}

}  // namespace lm::api
