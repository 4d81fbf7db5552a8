// Evaluating every frame of a morph folder (include/levelmorph/frame_evaluation.h).
#include "levelmorph/frame_evaluation.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluation_json.h"

namespace lm {

namespace {

namespace fs = std::filesystem;

void writeText(const fs::path& p, const std::string& text) {
  writeStreamAtomically(p.string(), [&](std::ostream& o) { o << text; });
}

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// Marks a work folder as an evaluation's, written as soon as the folder is made: such a folder (or an empty
// one) may be emptied for the next evaluation; any other is refused, so a user's folder given as `-o` is
// never emptied. Folders evaluated before the marker existed are known by what only an evaluation writes:
// a case's levelmorph_case.json or evaluation.json, or a result.json that names its evaluator.
constexpr const char* kEvaluationMarker = ".levelmorph-evaluation";

bool isEvaluationFolder(const fs::path& d) {
  std::error_code ec;
  for (const char* f : {kEvaluationMarker, "levelmorph_case.json", "evaluation.json"})
    if (fs::is_regular_file(d / f, ec)) return true;
  std::ifstream in(d / "result.json");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  return j.is_object() && j.contains("evaluator") && j.contains("status");
}

// A fresh, empty work folder for one evaluation: made, or emptied when it is an evaluation's (above).
void freshDir(const fs::path& d) {
  std::error_code ec;
  if (fs::exists(fs::symlink_status(d, ec))) {
    if (!fs::is_directory(fs::symlink_status(d, ec)))
      throw Error(d.string(), "exists and is not a folder; choose another work folder");
    if (!fs::is_empty(d, ec) && !isEvaluationFolder(d))
      throw Error(d.string(), std::string("exists and is not a levelmorph evaluation folder (it has no ") +
                                  kEvaluationMarker + "); move it away or choose another work folder");
  }
  fs::remove_all(d, ec);
  fs::create_directories(d, ec);
  if (ec) throw Error(d.string(), "cannot create the work folder: " + ec.message());
  writeText(d / kEvaluationMarker, "{\"written_by\": \"levelmorph evaluate\", \"version\": 1}\n");
}

// A free-text field of evaluation.csv: commas and newlines become ';'.
std::string csvText(std::string s) {
  for (char& c : s)
    if (c == ',' || c == '\n') c = ';';
  return s;
}

// One row of evaluation.csv.
std::string csvRow(const Evaluator& ev, const FrameEvaluation& f) {
  const Evaluation& e = f.evaluation;
  std::string row = std::to_string(f.index) + "," + f.stl + "," + (e.ok() ? "done" : "failed");
  for (const auto& n : ev.objectiveNames()) row += "," + (e.objectives.count(n) ? num(e.objectives.at(n)) : "");
  auto d = [&](const char* k) { return e.diagnostics.count(k) ? num(e.diagnostics.at(k)) : std::string(); };
  return row + "," + num(e.seconds) + "," + d("cells") + "," + d("iterations") + "," + csvText(e.reason) + "," +
         csvText(e.startedFrom) + "\n";
}

}  // namespace

Evaluation evaluateInFreshFolder(Evaluator& ev, const std::string& stl, const std::string& workDir, uint64_t seed,
                                 const StartHint& start) {
  // The hinted folder is another evaluation's, only read: emptying it would destroy the solution.
  std::error_code ec;
  if (!start.caseDir.empty() && fs::exists(start.caseDir, ec) && fs::equivalent(start.caseDir, workDir, ec))
    throw Error(workDir, "the work folder is the folder the evaluation would start from");
  freshDir(workDir);
  const Evaluation e =
      start.caseDir.empty() ? ev.evaluate(stl, workDir, seed) : ev.evaluateFrom(stl, workDir, seed, start);
  writeText(fs::path(workDir) / "result.json", evaluationToJson(e, ev.name(), stl));
  return e;
}

int MorphFolderEvaluation::succeeded() const {
  int n = 0;
  for (const auto& f : frames) n += f.evaluation.ok();
  return n;
}

MorphFolderEvaluation evaluateMorphFolder(const std::string& dir, std::unique_ptr<Evaluator> ev,
                                          const EvaluatorSpec& specIn, const FrameEvaluationOptions& opt,
                                          const FrameEvaluationEvents& events, const EvaluatorFactory& make) {
  if (!ev) throw Error(dir, "no evaluator given");
  EvaluatorSpec spec = specIn;
  std::error_code ec;
  const fs::path folder(dir);
  const fs::path frames = folder / "frames";
  if (!fs::is_directory(frames, ec))
    throw Error(dir, "not a morph folder (no frames/ inside); give an STL or a levelmorph morph output");
  std::vector<fs::path> stls;
  for (const auto& f : fs::directory_iterator(frames, ec))
    if (f.path().extension() == ".stl") stls.push_back(f.path());
  std::sort(stls.begin(), stls.end());
  if (stls.empty()) throw Error(frames.string(), "no .stl frames");
  std::vector<size_t> pick;
  for (size_t i = 0; i < stls.size(); i += size_t(std::max(1, opt.every))) pick.push_back(i);
  if (pick.back() != stls.size() - 1) pick.push_back(stls.size() - 1);
  const fs::path work = opt.workDir.empty() ? folder / "eval" : fs::path(opt.workDir);
  fs::create_directories(work, ec);

  MorphFolderEvaluation res;
  res.workDir = work.string();
  res.summary = (folder / "evaluation.json").string();
  nlohmann::json out;
  out["evaluator"] = ev->name();
  if (opt.sizeDomain && spec.kind == "openfoam") {
    const auto* drag = dynamic_cast<const OpenFoamDragEvaluator*>(ev.get());
    if (!drag) throw Error(dir, "domain sizing applies to the drag case only");
    if (events.sizing) events.sizing(stls.front().filename().string(), stls.back().filename().string());
    // The drag evaluator's own options: the spec's with its timeout applied.
    const DomainSizing ds =
        sizeDomain({stls.front().string(), stls.back().string()}, (work / "sizing").string(), drag->options());
    if (events.sized) events.sized(ds);
    spec.openfoam.domain = ds.domain;
    ev = make(spec);
    out["domain"] = {{"upstream", ds.domain.upstream},
                     {"downstream", ds.domain.downstream},
                     {"lateral", ds.domain.lateral},
                     {"sizing_rounds", ds.rounds},
                     {"sizing_ok", ds.ok},
                     {"wall_disturbances", ds.deficits}};
  }
  out["frames"] = nlohmann::json::array();
  std::string csv = "index,frame,status";
  for (const auto& n : ev->objectiveNames()) csv += "," + n;
  csv += ",seconds,cells,iterations,reason,started_from\n";
  StartHint previous;  // the nearest earlier frame evaluated successfully
  for (size_t i : pick) {
    FrameEvaluation f;
    f.index = i;
    f.stl = "frames/" + stls[i].filename().string();
    const std::string frameDir = (work / stls[i].stem()).string();
    f.evaluation = evaluateInFreshFolder(*ev, stls[i].string(), frameDir, uint64_t(i), previous);
    if (f.evaluation.ok()) previous.caseDir = frameDir;
    if (events.frame) events.frame(*ev, f);
    nlohmann::json j = evaluationToJsonValue(f.evaluation, ev->name(), f.stl);
    j["index"] = i;
    out["frames"].push_back(j);
    csv += csvRow(*ev, f);
    writeText(res.summary, out.dump(2) + "\n");
    writeText(folder / "evaluation.csv", csv);
    res.frames.push_back(std::move(f));
  }
  return res;
}

}  // namespace lm
