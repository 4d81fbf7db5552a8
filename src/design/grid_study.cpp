// The parents and the best shape of a design run on three mesh levels, and their GCI
// (include/levelmorph/grid_study.h).
#include "levelmorph/grid_study.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluation_json.h"
#include "levelmorph/film_cooling.h"
#include "levelmorph/frame_evaluation.h"
#include "levelmorph/openfoam.h"
#include "levelmorph/store.h"

namespace lm {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A finished level of an earlier call, by the same evaluator: reused (the study is resumable).
std::optional<Evaluation> earlier(const fs::path& dir, const std::string& evaluator) {
  std::error_code ec;
  const fs::path result = dir / "result.json";
  if (!fs::exists(result, ec)) return std::nullopt;
  const json j = json::parse(readText(result), nullptr, false);
  if (!j.is_object() || j.value("evaluator", "") != evaluator) return std::nullopt;
  try {
    Evaluation e = evaluationFromJsonValue(j, result.string());
    if (e.ok()) return e;
  } catch (const Error&) {
  }
  return std::nullopt;
}

void study(GridStudyShape& s, const std::string& objective, const std::vector<std::string>& names) {
  s.values.clear();
  s.cells.clear();
  for (const Evaluation& e : s.levels) {
    const auto v = e.objectives.find(objective);
    s.values.push_back(e.ok() && v != e.objectives.end() ? v->second : kNaN);
    const auto c = e.diagnostics.find("cells");
    s.cells.push_back(c != e.diagnostics.end() ? c->second : kNaN);
  }
  if (s.values.size() != 3) return;
  for (size_t i = 0; i < 3; ++i)
    if (!std::isfinite(s.values[i]) || !(s.cells[i] > 0)) {
      s.gci.note = "no value on the " + names[i] + " level" + (s.levels[i].ok() ? "" : ": " + s.levels[i].reason);
      return;
    }
  // Level 1 is the finest: the study's last.
  s.r21 = refinementRatio(s.cells[2], s.cells[1]);
  s.r32 = refinementRatio(s.cells[1], s.cells[0]);
  s.gci = gridConvergence(s.values[2], s.values[1], s.values[0], s.r21, s.r32);
}

GridStudyShape studyShape(const std::string& label, int64_t id, const std::string& stl) {
  GridStudyShape s;
  s.label = label;
  s.shapeId = id;
  s.stl = stl;
  return s;
}

json toJson(const GridStudy& g) {
  json j;
  j["objective"] = g.objective;
  j["levels"] = g.levels;
  j["shapes"] = json::array();
  for (const auto& s : g.shapes) {
    json v;
    v["label"] = s.label;
    v["shape_id"] = s.shapeId;
    v["stl"] = s.stl;
    v["values"] = json::array();
    for (double x : s.values) v["values"].push_back(std::isfinite(x) ? json(x) : json(nullptr));
    v["cells"] = json::array();
    for (double x : s.cells) v["cells"].push_back(std::isfinite(x) ? json(x) : json(nullptr));
    v["work_dirs"] = json::array();
    for (const auto& e : s.levels) v["work_dirs"].push_back(e.workDir);
    v["r21"] = s.r21;
    v["r32"] = s.r32;
    v["gci"] = {{"ok", s.gci.ok},
                {"note", s.gci.note},
                {"oscillatory", s.gci.oscillatory},
                {"p", s.gci.p},
                {"extrapolated", s.gci.extrapolated},
                {"relative_error", s.gci.relativeError},
                {"extrapolated_error", s.gci.extrapolatedError},
                {"gci_fine", s.gci.gciFine},
                {"gci_coarse", s.gci.gciCoarse},
                {"asymptotic_ratio", s.gci.asymptoticRatio}};
    j["shapes"].push_back(v);
  }
  return j;
}

// The study's levels are mesh presets, which only the OpenFOAM cases have.
void requireMeshPresets(const EvaluatorSpec& spec) {
  if (spec.kind != "openfoam")
    throw Error("kind",
                "the grid study refines the mesh: only the OpenFOAM cases have mesh levels, not '" + spec.kind + "'");
}

}  // namespace

std::vector<GridStudyLevel> presetLevels(const EvaluatorSpec& base, const std::vector<std::string>& names) {
  requireMeshPresets(base);
  const bool film = base.flowCase == "film-cooling";
  std::vector<GridStudyLevel> out;
  for (const auto& n : names) {
    GridStudyLevel l{n, base};
    if (film)
      applyFilmCoolingPreset(l.spec.filmCooling.mesh, n);
    else
      applyMeshPreset(l.spec.openfoam, n);
    out.push_back(l);
  }
  return out;
}

std::vector<std::string> defaultGridLevels(const EvaluatorSpec& spec) {
  requireMeshPresets(spec);
  if (spec.flowCase == "film-cooling") return {"coarse", "medium", "fine"};
  return {"coarse", "default", "fine"};
}

GridStudy runGridStudy(const std::string& runDir, const std::vector<GridStudyLevel>& levels,
                       const std::function<void(const GridStudyShape&)>& shapeDone, const EvaluatorFactory& make) {
  if (levels.size() != 3) throw Error("levels", "the grid convergence index takes three mesh levels, coarse to fine");
  const fs::path db = fs::path(runDir) / "store.sqlite";
  std::error_code ec;
  if (!fs::exists(db, ec)) throw Error(runDir, "no design run here (store.sqlite is missing)");
  EvalStore st(db.string());
  const auto cfgText = st.meta("config");
  if (!cfgText) throw Error(db.string(), "not a levelmorph optimize store (no configuration)");
  const json cfg = json::parse(*cfgText, nullptr, false);
  if (!cfg.is_object() || !cfg.contains("objectives") || cfg["objectives"].empty())
    throw Error(db.string(), "the run has no objectives");
  GridStudy g;
  g.objective = cfg["objectives"][0][0].get<std::string>();
  const bool maximize = cfg["objectives"][0][1].get<std::string>() == "max";
  // Every level's evaluator first: a setting no shape would evaluate under stops the study before any solve.
  std::vector<std::unique_ptr<Evaluator>> evs;
  for (const auto& l : levels) {
    evs.push_back(make(l.spec));
    const auto names = evs.back()->objectiveNames();
    if (std::find(names.begin(), names.end(), g.objective) == names.end())
      throw Error(runDir, "the run's objective 1 is '" + g.objective + "', which the level '" + l.name +
                              "' evaluator (" + evs.back()->name() + ") does not return");
  }
  for (const auto& l : levels) g.levels.push_back(l.name);

  // The parents (the roots' first frames) and the best shape by objective 1 (ties: the lower id).
  std::vector<GridStudyShape> shapes;
  for (const auto& n : st.nodes())
    if (n.generation == 0 && n.shapeId)
      if (const auto r = st.get(n.shapeId))
        shapes.push_back(studyShape("parent " + n.label, n.shapeId, r->lineage.stl));
  int64_t best = 0;
  double bv = 0;
  for (const auto& s : st.shapes()) {
    const auto v = s.objectives.find(g.objective);
    if (!s.ok() || v == s.objectives.end() || !std::isfinite(v->second)) continue;
    if (!best || (maximize ? v->second > bv : v->second < bv)) {
      best = s.id;
      bv = v->second;
    }
  }
  bool bestIsParent = false;
  for (auto& s : shapes)
    if (s.shapeId == best) {
      s.label += " (best)";
      bestIsParent = true;
    }
  if (best && !bestIsParent) shapes.push_back(studyShape("best", best, st.get(best)->lineage.stl));
  if (shapes.empty()) throw Error(runDir, "the run has no evaluated shapes");

  for (auto& s : shapes) {
    for (size_t i = 0; i < levels.size(); ++i) {
      const fs::path dir = fs::path(runDir) / "gci" / std::to_string(s.shapeId) / levels[i].name;
      if (auto e = earlier(dir, evs[i]->name())) {
        s.levels.push_back(*e);
        continue;
      }
      s.levels.push_back(evaluateInFreshFolder(*evs[i], s.stl, dir.string(), 0));
    }
    study(s, g.objective, g.levels);
    if (shapeDone) shapeDone(s);
    g.shapes.push_back(s);
  }
  g.path = (fs::path(runDir) / "gci.json").string();
  writeStreamAtomically(g.path, [&](std::ostream& o) { o << toJson(g).dump(2) << "\n"; });
  return g;
}

std::optional<GridStudy> readGridStudy(const std::string& runDir) {
  const fs::path p = fs::path(runDir) / "gci.json";
  std::error_code ec;
  if (!fs::exists(p, ec)) return std::nullopt;
  const json j = json::parse(readText(p), nullptr, false);
  if (!j.is_object()) throw Error(p.string(), "not a grid study (a JSON object)");
  GridStudy g;
  g.path = p.string();
  g.objective = j.value("objective", "");
  for (const auto& l : j.value("levels", json::array())) g.levels.push_back(l.get<std::string>());
  for (const auto& v : j.value("shapes", json::array())) {
    GridStudyShape s;
    s.label = v.value("label", "");
    s.shapeId = v.value("shape_id", int64_t(0));
    s.stl = v.value("stl", "");
    for (const auto& x : v.value("values", json::array())) s.values.push_back(x.is_number() ? x.get<double>() : kNaN);
    for (const auto& x : v.value("cells", json::array())) s.cells.push_back(x.is_number() ? x.get<double>() : kNaN);
    s.r21 = v.value("r21", 0.0);
    s.r32 = v.value("r32", 0.0);
    const json c = v.value("gci", json::object());
    s.gci.ok = c.value("ok", false);
    s.gci.note = c.value("note", "");
    s.gci.oscillatory = c.value("oscillatory", false);
    s.gci.p = c.value("p", 0.0);
    s.gci.extrapolated = c.value("extrapolated", 0.0);
    s.gci.relativeError = c.value("relative_error", 0.0);
    s.gci.extrapolatedError = c.value("extrapolated_error", 0.0);
    s.gci.gciFine = c.value("gci_fine", 0.0);
    s.gci.gciCoarse = c.value("gci_coarse", 0.0);
    s.gci.asymptoticRatio = c.value("asymptotic_ratio", 0.0);
    g.shapes.push_back(s);
  }
  return g;
}

}  // namespace lm
