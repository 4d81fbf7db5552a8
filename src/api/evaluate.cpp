// Objectives and one-shape evaluation from the scripting layers (include/levelmorph/api.h): script
// functions as evaluators, the built-in geometric and command evaluators by their scripting options.
#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <set>

#include "levelmorph/api.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluator_spec.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/objectives.h"
#include "options.h"

namespace lm::api {

namespace fs = std::filesystem;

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
      if (it == values.end())
        missing += (missing.empty() ? "" : ", ") + n;
      else
        e.objectives[n] = it->second;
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

EvaluateRequest evaluateRequest(const Options& opts) {
  checkOptions("evaluate", opts);
  EvaluateRequest r;
  if (const OptionValue* v = find(opts, "work_dir")) {
    auto* s = std::get_if<std::string>(v);
    if (!s) throw Error("evaluate", "option 'work_dir' must be a string");
    r.workDir = *s;
  }
  if (const OptionValue* v = find(opts, "seed")) {
    auto* d = std::get_if<double>(v);
    if (!d || *d < 0) throw Error("evaluate", "option 'seed' must be a non-negative integer");
    r.seed = uint64_t(*d);
  }
  r.startFrom = string(opts, "evaluate", "start_from", "");
  return r;
}

namespace {

// A work folder evaluateShape made itself under the system temp folder: removed when the evaluation is
// over, since nobody asked for it and nothing else will ever remove it (every scripted evaluate() without
// a work_dir left one behind before).
struct TempWorkDir {
  std::string path;
  ~TempWorkDir() {
    std::error_code ec;
    if (!path.empty()) fs::remove_all(path, ec);
  }
};

}  // namespace

Evaluation evaluateShape(Evaluator& ev, const TriMesh* mesh, const std::string& stlPath, std::string workDir,
                         uint64_t seed, const std::string& startFrom) {
  TempWorkDir temp;
  if (workDir.empty()) {
    std::string tmpl = (fs::temp_directory_path() / "levelmorph-eval-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw Error("evaluate", "cannot create a temporary work folder");
    workDir = temp.path = tmpl;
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
  if (!startFrom.empty()) {
    std::error_code ec;
    if (fs::exists(startFrom, ec) && fs::equivalent(startFrom, workDir, ec))
      throw Error("evaluate", "option 'start_from': the work folder itself (it is only read)");
  }
  Evaluation e =
      startFrom.empty() ? ev.evaluate(stl, workDir, seed) : ev.evaluateFrom(stl, workDir, seed, StartHint{startFrom});
  if (!temp.path.empty()) e.workDir.clear();  // removed on return: nothing to point at
  return e;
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

}  // namespace lm::api
