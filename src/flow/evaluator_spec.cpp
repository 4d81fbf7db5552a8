// The evaluator factory: an EvaluatorSpec in, the evaluator it describes out; and the objective parser.
#include "levelmorph/evaluator_spec.h"

#include <algorithm>
#include <cstdio>

#include "levelmorph/error.h"

namespace lm {

namespace {

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::unique_ptr<Evaluator> makeGeometric(const EvaluatorSpec& s) {
  GeometricOptions g = s.geometric;
  if (!s.objectives.empty()) g.objectives = s.objectiveNames();
  return std::make_unique<GeometricEvaluator>(g);
}

std::unique_ptr<Evaluator> makeCommand(const EvaluatorSpec& s) {
  CommandOptions c = s.command;
  if (!s.objectives.empty()) c.objectives = s.objectiveNames();
  if (s.timeoutSeconds > 0) c.timeoutSeconds = s.timeoutSeconds;
  if (!(c.timeoutSeconds > 0)) throw Error("timeout_seconds", "must be positive");
  return std::make_unique<CommandEvaluator>(c);
}

std::unique_ptr<Evaluator> makeDrag(const EvaluatorSpec& s) {
  OpenFoamOptions of = s.openfoam;
  if (s.timeoutSeconds > 0) of.timeoutSeconds = s.timeoutSeconds;
  // The drag case returns cd only; asking for another objective would fail every evaluation later.
  for (const auto& o : s.objectives)
    if (o.name != "cd") throw Error("objectives", "the OpenFOAM drag case returns cd, not '" + o.name + "'");
  checkOpenFoamOptions(of);
  requireOpenFoam(of);  // after the settings: they are checked even where OpenFOAM is not installed
  return std::make_unique<OpenFoamDragEvaluator>(of);
}

std::unique_ptr<Evaluator> makeFilmCooling(const EvaluatorSpec& s) {
  FilmCoolingOptions fc = s.filmCooling;
  if (s.timeoutSeconds > 0) fc.timeoutSeconds = s.timeoutSeconds;
  for (const auto& o : s.objectives)
    if (o.name != "eta" && o.name != "mdot")
      throw Error("objectives", "the OpenFOAM film-cooling case returns eta and mdot, not '" + o.name + "'");
  (void)planFilmCooling(fc);  // the settings first: checked even where OpenFOAM is not installed
  requireFilmCoolingTools(fc);
  return std::make_unique<FilmCoolingEvaluator>(fc);
}

// Every evaluator the factory builds, one entry each. A new kind, or a new OpenFOAM case (kind "openfoam",
// its own case name), is one entry here; `flowCase` is empty for kinds without cases.
struct Maker {
  const char* kind;
  const char* flowCase;
  std::unique_ptr<Evaluator> (*make)(const EvaluatorSpec&);
};
constexpr Maker kMakers[] = {
    {"geometric", "", makeGeometric},
    {"openfoam", "drag", makeDrag},
    {"openfoam", "film-cooling", makeFilmCooling},
    {"command", "", makeCommand},
};

const Maker& findMaker(const EvaluatorSpec& spec) {
  bool kindKnown = false;
  for (const Maker& m : kMakers) {
    if (spec.kind != m.kind) continue;
    kindKnown = true;
    if (!*m.flowCase || spec.flowCase == m.flowCase) return m;
  }
  if (!kindKnown)
    throw Error("kind", "unknown evaluator kind '" + spec.kind + "' (known: " + joined(evaluatorKinds()) + ")");
  throw Error("case", "unknown OpenFOAM case '" + spec.flowCase + "' (known: " + joined(openFoamCases()) + ")");
}

}  // namespace

ObjectiveSpec parseObjective(const std::string& text) {
  ObjectiveSpec o{text, false};
  if (const auto c = text.rfind(':'); c != std::string::npos) {
    const std::string dir = text.substr(c + 1);
    if (dir != "min" && dir != "max")
      throw Error("objectives", "'" + text + "': the direction after ':' must be min or max (NAME:min or NAME:max)");
    o.name = text.substr(0, c);
    o.maximize = dir == "max";
  }
  if (o.name.empty()) throw Error("objectives", "'" + text + "': the name is empty (NAME:min or NAME:max)");
  return o;
}

std::vector<ObjectiveSpec> parseObjectiveList(const std::string& text) {
  std::vector<ObjectiveSpec> out;
  if (text.empty()) return out;
  for (size_t start = 0; start <= text.size();) {
    size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(start, end - start);
    if (item.empty()) throw Error("objectives", "'" + text + "' has an empty entry (NAME:min or NAME:max, ...)");
    out.push_back(parseObjective(item));
    start = end + 1;
  }
  return out;
}

std::string formatObjective(const ObjectiveSpec& o) { return o.name + (o.maximize ? ":max" : ":min"); }

std::vector<std::string> EvaluatorSpec::objectiveNames() const {
  std::vector<std::string> names;
  for (const auto& o : objectives) names.push_back(o.name);
  return names;
}

std::vector<std::string> evaluatorKinds() {
  std::vector<std::string> kinds;
  for (const Maker& m : kMakers)
    if (std::find(kinds.begin(), kinds.end(), m.kind) == kinds.end()) kinds.push_back(m.kind);
  return kinds;
}

std::vector<std::string> openFoamCases() {
  std::vector<std::string> cases;
  for (const Maker& m : kMakers)
    if (std::string(m.kind) == "openfoam") cases.push_back(m.flowCase);
  return cases;
}

void checkEvaluatorKind(const EvaluatorSpec& spec) { findMaker(spec); }

std::unique_ptr<Evaluator> makeEvaluator(const EvaluatorSpec& spec) { return findMaker(spec).make(spec); }

std::string measuredRepeatabilities() {
  using D = OpenFoamDragEvaluator;
  char s[400];
  std::snprintf(s, sizeof s,
                "for drag's cd %.1f %% on the default mesh (%.1f %% over 3 placements), %.1f %% on the coarse "
                "(%.1f %% with the strict layer check), %.1f %% on the fine, %.1f %% with SIMPLE; %.1f %% for film "
                "cooling's eta, %.1f %% for its mdot; 0 for exact objectives",
                100 * D::kDragRepeatability, 100 * D::kDragRepeatabilityPlaced3,
                100 * D::kDragRepeatabilityCoarseRelaxed, 100 * D::kDragRepeatabilityCoarse,
                100 * D::kDragRepeatabilityFine, 100 * D::kDragRepeatabilitySimple,
                100 * FilmCoolingEvaluator::kEtaRepeatability, 100 * FilmCoolingEvaluator::kMassFlowRepeatability);
  return s;
}

}  // namespace lm
