// The scripting API: one table of operations, one set of names, shared by the Lua bindings
// (`levelmorph run script.lua`) and the Python module (`import levelmorph`).
//
// Both bindings are thin: they convert arguments, call the functions below (or the library directly) and
// convert results. Everything with a meaning -- option names and their checks, how a morph is run, the
// fields of a frame record or of mesh info -- lives here once, so the two languages cannot drift apart.
// This is a layer of its own (lm_api, src/api/) that links no interpreter: src/lua/ and python/ sit on it.
// docs/SCRIPTING.md embeds referenceMarkdown(); a test checks it is current and that both bindings expose
// every name listed.
#pragma once
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "levelmorph/design.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluate.h"
#include "levelmorph/file_io.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/morph.h"
#include "levelmorph/rasterise.h"
#include "levelmorph/sdf_grid.h"
#include "levelmorph/solid.h"
#include "levelmorph/trimesh.h"

namespace lm::api {

// Where an operation lives: a module function (lm.NAME), a method (obj:NAME in Lua, obj.NAME in Python)
// of one of the value types, or an operator on Solid.
enum class Scope { Module, Solid, Grid, Mesh, Objective };

struct Operation {
  std::string_view name;  // the same in Lua and Python
  Scope scope;
  std::string_view args;     // as documented, e.g. "r" or "a, b, {frames=, res=, ...}"
  std::string_view returns;  // e.g. "Solid"
  std::string_view summary;  // one line
  bool pythonOnly = false;   // numpy views and other Python-only conveniences
};

// Every operation, in documentation order.
std::span<const Operation> operations();
const char* scopeName(Scope s);  // "lm", "Solid", "Grid", "Mesh", "Objective"

// Named fields of the records the bindings build (frame records, mesh info, morph results, evaluations).
enum class FieldType { Integer, Number, Boolean, String, Table, List };  // Table: name -> number
struct FieldDoc {
  std::string_view name;
  FieldType type;
  std::string_view summary;
};
std::span<const FieldDoc> frameFields();       // of each morph frame record
std::span<const FieldDoc> morphFields();       // of the morph result (besides its frames)
std::span<const FieldDoc> meshInfoFields();    // of Mesh:info()
std::span<const FieldDoc> evaluationFields();  // of the result of evaluate()
std::span<const FieldDoc> optimizeFields();    // of the result of optimize()
// The British spelling, as earlier programs call it.
inline std::span<const FieldDoc> optimiseFields() { return optimizeFields(); }

// The Markdown that docs/SCRIPTING.md holds between its "<!-- api:begin -->" and "<!-- api:end -->"
// markers: operations, operators, options and fields.
std::string referenceMarkdown();

// --- option tables ---
// A value given in an option table: number, boolean, string, solid, or list of numbers.
using OptionValue = std::variant<double, bool, std::string, Solid, std::vector<double>>;
using Options = std::map<std::string, OptionValue>;

// Throws lm::Error(op, "unknown option ...") for a name that `op` does not take (listing the ones it
// does), and for a value of the wrong type or range. `op` may be an operation's alias ("voxelise").
void checkOptions(std::string_view op, const Options& opts);

// --- the core's fields in errors ---
/// @brief The option that sets a field the core names in its errors: "resolution" -> "res",
/// "run_dir" -> "output". Empty when `field` is not such a field (a file, an operation, ...).
std::string_view optionOfField(std::string_view field);
/// @brief The one-line message of `e` for a script: a field is written as the binding writes its option,
/// the option's name followed by `assign` (" =" in Lua, "=" in Python: "res =: ..."); any other error's
/// message as it is.
std::string scriptMessage(const Error& e, std::string_view assign);

LatticeOptions latticeOptions(const Options& opts, std::string_view op);  // res, voxel, band

struct MorphRequest {
  MorphOptions options;
  std::string output;       // folder for morphToFolder; empty = in memory
  bool vdb = false;         // with output: also .vdb per frame
  bool keepMeshes = false;  // return each frame's mesh
};
MorphRequest morphRequest(const Options& opts);

struct MorphRun {
  MorphResult result;
  std::vector<std::shared_ptr<TriMesh>> meshes;  // one per frame when keepMeshes
};
// Runs the morph as the request says: lm::morphToFolder when `output` is set, else lm::morph with a sink
// that extracts and measures each frame the same way (so the records are identical either way).
MorphRun runMorph(const Solid& a, const Solid& b, const MorphRequest& req, const ProgressFn& progress = {});

// --- values of records ---
double frameValue(const FrameRecord& r, std::string_view field);  // integers and booleans as 0/1...
void setFrameValue(FrameRecord& r, std::string_view field, double v);
double meshInfoValue(const MeshStats& s, std::string_view field);

// Writes frame records by extension: .csv (full precision, %.17g) or .json. Both bindings call this, so
// the same records give the same bytes.
void writeFrames(const std::string& path, const std::vector<FrameRecord>& frames);

// --- inputs and outputs by name ---
// The io layer's files by extension (include/levelmorph/file_io.h), under the names the bindings call.
using lm::loadSolid;     // primitive spec or mesh file
using lm::readGrid;      // .vdb, .vti
using lm::writeGrid;     // .vdb, .vti
using lm::writeSurface;  // .stl, .obj, .vtp

// --- objectives ---
// An Evaluator backed by a script function, called as fn(stl_path, work_dir) -> {name = number, ...}.
// The binding supplies `call`, which runs the function (taking whatever lock its interpreter needs) and
// returns the values or throws. A throwing call or a missing objective becomes Status::Failed.
class FunctionEvaluator : public Evaluator {
 public:
  using Call = std::function<std::map<std::string, double>(const std::string& stlPath, const std::string& workDir)>;
  FunctionEvaluator(std::string name, std::vector<std::string> objectives, Call call);
  std::string name() const override { return name_; }
  std::vector<std::string> objectiveNames() const override { return objectives_; }
  Evaluation evaluate(const std::string& stlPath, const std::string& workDir, uint64_t seed) override;

 private:
  std::string name_;
  std::vector<std::string> objectives_;
  Call call_;
};

// The built-in evaluators (include/levelmorph/objectives.h) by the scripting names and options.
std::shared_ptr<Evaluator> geometricObjective(const std::vector<std::string>& names, const Options& opts);
// An OpenFOAM case as an objective: "drag" (cd) or "film-cooling" (eta, mdot), options as the table says.
std::shared_ptr<Evaluator> openfoamObjective(const std::string& flowCase, const Options& opts);
// The film-cooling parents ("circle", "square", "triangle") and the morphed exit region
// (include/levelmorph/film_cooling.h), with the geometry options.
Solid filmCoolingHoleSolid(const std::string& shape, const Options& opts);
Solid filmCoolingRegionSolid(const Options& opts);
std::shared_ptr<Evaluator> commandObjective(const std::string& command, const std::vector<std::string>& names,
                                            const Options& opts);

// The micro-GA (include/levelmorph/design.h) over a ring of parents with a local executor.
struct OptimizeRun {
  OptimizeResult result;
  std::string bestStl;
  std::map<std::string, double> bestObjectives;
};
/// @brief Runs (or resumes) the micro-GA in option `output` with a local executor of `workers` threads.
/// @param parents    the first ring, at least two
/// @param sources    how each parent was given (a spec or a file), recorded in the store
/// @param evaluator  the objective
/// @param opts       the option table (checkOptions)
/// @param op         the name the script called, "optimize" or its alias "optimise", which errors name
/// @throw Error for a bad option or configuration, or when `output` holds a run with other settings
OptimizeRun runOptimize(const std::vector<Solid>& parents, const std::vector<std::string>& sources,
                        const std::shared_ptr<Evaluator>& evaluator, const Options& opts,
                        std::string_view op = "optimize");

// evaluate()'s options: where and with which seed (checked once here for both bindings).
struct EvaluateRequest {
  std::string workDir;  // empty: a fresh folder under the system temp folder, removed afterwards
  uint64_t seed = 0;
  std::string startFrom;  // a nearby evaluated shape's work folder (Evaluator::evaluateFrom); empty: cold
};
EvaluateRequest evaluateRequest(const Options& opts);

// Evaluates a mesh (written as a binary STL into the work folder) or an existing STL file. `workDir`
// empty: a fresh folder under the system temp folder, removed when the evaluation is over (the result's
// workDir is then empty; give a folder to keep the case). `startFrom` non-empty: evaluateFrom() with it as the
// hint. Never throws for a failed evaluation.
Evaluation evaluateShape(Evaluator& ev, const TriMesh* mesh, const std::string& stlPath, std::string workDir,
                         uint64_t seed, const std::string& startFrom = {});

}  // namespace lm::api
