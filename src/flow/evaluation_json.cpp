// JSON codecs of Evaluation and EvaluatorSpec (format: include/levelmorph/evaluation_json.h).
#include "levelmorph/evaluation_json.h"

#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "levelmorph/error.h"

namespace lm {

using nlohmann::json;

namespace {

// --- Every field of each options struct, listed once: the writer and the reader both walk these lists, so
// a field added to a struct is added here and nowhere else. `O` is the struct, const for the writer.

template <class V, class O>
void domainFields(V& v, O& d) {
  v("upstream", d.upstream);
  v("downstream", d.downstream);
  v("lateral", d.lateral);
}

template <class V, class O>
void openFoamFields(V& v, O& o) {
  v("re", o.re);
  v("laminar", o.laminar);
  v("turbulence_intensity", o.turbulenceIntensity);
  v("viscosity_ratio", o.viscosityRatio);
  v("ref_area", o.refArea);
  v("ref_length", o.refLength);
  v("domain", o.domain);
  v("background_cells", o.backgroundCells);
  v("surface_level", o.surfaceLevel);
  v("wake_level", o.wakeLevel);
  v("wake_length", o.wakeLength);
  v("wake_width", o.wakeWidth);
  v("layers", o.layers);
  v("layer_expansion", o.layerExpansion);
  v("final_layer_thickness", o.finalLayerThickness);
  v("relaxed_layer_quality", o.relaxedLayerQuality);
  v("feature_angle", o.featureAngle);
  v("location_in_mesh", o.locationInMesh);
  v("placements", o.placements);
  v("iterations", o.iterations);
  v("double_if_not_converged", o.doubleIfNotConverged);
  v("stop_when_converged", o.stopWhenConverged);
  v("min_iterations", o.minIterations);
  v("warm_min_iterations", o.warmMinIterations);
  v("warm_start", o.warmStart);
  v("average_window", o.averageWindow);
  v("cd_tolerance", o.cdTolerance);
  v("cd_drift", o.cdDrift);
  v("simplec", o.simplec);
  v("relax_u", o.relaxU);
  v("relax_p", o.relaxP);
  v("relax_turbulence", o.relaxTurbulence);
  v("np", o.np);
  v("timeout_seconds", o.timeoutSeconds);
  v("foam_dir", o.foamDir);
}

template <class V, class O>
void geometricFields(V& v, O& o) {
  v("objectives", o.objectives);
  v("reference", o.reference);
  v("resolution", o.resolution);
}

template <class V, class O>
void commandFields(V& v, O& o) {
  v("command", o.command);
  v("objectives", o.objectives);
  v("timeout_seconds", o.timeoutSeconds);
}

template <class V, class O>
void filmCoolingGeometryFields(V& v, O& g) {
  v("diameter", g.diameter);
  v("inclination", g.inclinationDeg);
  v("length", g.lengthOverD);
  v("pitch", g.pitchOverD);
  v("upstream", g.upstream);
  v("downstream", g.downstream);
  v("channel_height", g.channelHeight);
  v("plenum_height", g.plenumHeight);
  v("column_margin", g.columnMargin);
  v("plenum_margin", g.plenumMargin);
  v("exit_fraction", g.exitFraction);
  v("test_length", g.testLength);
}

template <class V, class O>
void filmCoolingConditionFields(V& v, O& c) {
  v("crossflow_total_temperature", c.crossflowTotalTemperature);
  v("crossflow_total_pressure", c.crossflowTotalPressure);
  v("plenum_total_temperature", c.plenumTotalTemperature);
  v("plenum_total_pressure", c.plenumTotalPressure);
  v("blowing_ratio", c.blowingRatio);
  v("reynolds", c.reynolds);
  v("turbulence_intensity", c.turbulenceIntensity);
  v("viscosity_ratio", c.viscosityRatio);
}

template <class V, class O>
void filmCoolingMeshFields(V& v, O& m) {
  v("cells_per_d", m.cellsPerD);
  v("channel_cells_y", m.channelCellsY);
  v("wall_grading", m.wallGrading);
  v("surface_level", m.surfaceLevel);
  v("feature_level", m.featureLevel);
  v("jet_level", m.jetLevel);
  v("jet_length", m.jetLength);
  v("jet_height", m.jetHeight);
  v("near_level", m.nearLevel);
  v("near_length", m.nearLength);
  v("near_height", m.nearHeight);
  v("lateral_splits", m.lateralSplits);
  v("lateral_length", m.lateralLength);
  v("lateral_height", m.lateralHeight);
  v("lateral_width", m.lateralWidth);
  v("hole_layers", m.holeLayers);
}

template <class V, class O>
void filmCoolingFields(V& v, O& o) {
  v("geometry", o.geometry);
  v("conditions", o.conditions);
  v("mesh", o.mesh);
  v("iterations", o.iterations);
  v("min_iterations", o.minIterations);
  v("warm_min_iterations", o.warmMinIterations);
  v("warm_start", o.warmStart);
  v("double_if_not_converged", o.doubleIfNotConverged);
  v("simplec", o.simplec);
  v("average_window", o.averageWindow);
  v("tolerance", o.tolerance);
  v("eta_absolute_tolerance", o.etaAbsoluteTolerance);
  v("drift", o.drift);
  v("swing", o.swing);
  v("blowing_ratio_tolerance", o.blowingRatioTolerance);
  v("max_pressure_corrections", o.maxPressureCorrections);
  v("np", o.np);
  v("timeout_seconds", o.timeoutSeconds);
  v("foam_dir", o.foamDir);
}

// The kind-specific sections of a spec, by their JSON name.
template <class V, class S>
void specSections(V& v, S& s) {
  v("geometric", s.geometric);
  v("command", s.command);
  v("openfoam", s.openfoam);
  v("film_cooling", s.filmCooling);
}

// --- Writer: one JSON object per struct.

struct Writer {
  json& j;
  template <class T>
  void operator()(const char* key, const T& x) {
    j[key] = x;  // numbers, booleans, strings, string lists
  }
  void operator()(const char* key, const std::optional<Vec3>& p) {
    j[key] = p ? json{p->x, p->y, p->z} : json(nullptr);
  }
  void operator()(const char* key, const DomainOptions& d) {
    j[key] = section(d, domainFields<Writer, const DomainOptions>);
  }
  void operator()(const char* key, const OpenFoamOptions& o) {
    j[key] = section(o, openFoamFields<Writer, const OpenFoamOptions>);
  }
  void operator()(const char* key, const FilmCoolingOptions& o) {
    j[key] = section(o, filmCoolingFields<Writer, const FilmCoolingOptions>);
  }
  void operator()(const char* key, const FilmCoolingGeometry& o) {
    j[key] = section(o, filmCoolingGeometryFields<Writer, const FilmCoolingGeometry>);
  }
  void operator()(const char* key, const FilmCoolingConditions& o) {
    j[key] = section(o, filmCoolingConditionFields<Writer, const FilmCoolingConditions>);
  }
  void operator()(const char* key, const FilmCoolingMesh& o) {
    j[key] = section(o, filmCoolingMeshFields<Writer, const FilmCoolingMesh>);
  }
  void operator()(const char* key, const GeometricOptions& o) {
    j[key] = section(o, geometricFields<Writer, const GeometricOptions>);
  }
  void operator()(const char* key, const CommandOptions& o) {
    j[key] = section(o, commandFields<Writer, const CommandOptions>);
  }
  template <class O, class F>
  static json section(const O& o, F fields) {
    json s = json::object();
    Writer w{s};
    fields(w, o);
    return s;
  }
};

// --- Reader: checks each field's type and refuses fields it does not know (a misspelt setting would
// otherwise be silently replaced by its default). Errors name the field by its JSON path.

struct Reader {
  const json& j;
  std::string path;    // "openfoam." for the openfoam section
  std::string source;  // the file or option the JSON came from
  std::set<std::string> known = {};

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw Error(path + key, what + " (in " + source + ")");
  }
  template <class T>
  void operator()(const char* key, T& x) {
    known.insert(key);
    const auto it = j.find(key);
    if (it != j.end()) read(key, *it, x);
  }
  void read(const std::string& key, const json& v, double& x) const {
    if (!v.is_number()) fail(key, "must be a number");
    x = v.get<double>();
  }
  void read(const std::string& key, const json& v, int& x) const {
    if (!v.is_number_integer()) fail(key, "must be an integer");
    const auto n = v.get<long long>();
    if (n < std::numeric_limits<int>::min() || n > std::numeric_limits<int>::max()) fail(key, "is out of range");
    x = int(n);
  }
  void read(const std::string& key, const json& v, bool& x) const {
    if (!v.is_boolean()) fail(key, "must be true or false");
    x = v.get<bool>();
  }
  void read(const std::string& key, const json& v, std::string& x) const {
    if (!v.is_string()) fail(key, "must be a string");
    x = v.get<std::string>();
  }
  void read(const std::string& key, const json& v, std::vector<std::string>& x) const {
    if (!v.is_array()) fail(key, "must be a list of strings");
    x.clear();
    for (const auto& e : v) {
      if (!e.is_string()) fail(key, "must be a list of strings");
      x.push_back(e.get<std::string>());
    }
  }
  void read(const std::string& key, const json& v, std::optional<Vec3>& x) const {
    if (v.is_null()) {
      x.reset();
      return;
    }
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
      fail(key, "must be null or a point [x, y, z]");
    x = Vec3{v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
  }
  void read(const std::string& key, const json& v, DomainOptions& x) const {
    section(key, v, x, domainFields<Reader, DomainOptions>);
  }
  void read(const std::string& key, const json& v, OpenFoamOptions& x) const {
    section(key, v, x, openFoamFields<Reader, OpenFoamOptions>);
  }
  void read(const std::string& key, const json& v, FilmCoolingOptions& x) const {
    section(key, v, x, filmCoolingFields<Reader, FilmCoolingOptions>);
  }
  void read(const std::string& key, const json& v, FilmCoolingGeometry& x) const {
    section(key, v, x, filmCoolingGeometryFields<Reader, FilmCoolingGeometry>);
  }
  void read(const std::string& key, const json& v, FilmCoolingConditions& x) const {
    section(key, v, x, filmCoolingConditionFields<Reader, FilmCoolingConditions>);
  }
  void read(const std::string& key, const json& v, FilmCoolingMesh& x) const {
    section(key, v, x, filmCoolingMeshFields<Reader, FilmCoolingMesh>);
  }
  void read(const std::string& key, const json& v, GeometricOptions& x) const {
    section(key, v, x, geometricFields<Reader, GeometricOptions>);
  }
  void read(const std::string& key, const json& v, CommandOptions& x) const {
    section(key, v, x, commandFields<Reader, CommandOptions>);
  }
  template <class O, class F>
  void section(const std::string& key, const json& v, O& x, F fields) const {
    if (!v.is_object()) fail(key, "must be an object");
    Reader r{v, path + key + ".", source};
    fields(r, x);
    r.refuseUnknown();
  }
  void refuseUnknown() const {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (!known.count(it.key())) fail(it.key(), "unknown field");
  }
};

json numberMap(const std::map<std::string, double>& m) {
  json o = json::object();
  for (const auto& [k, v] : m) o[k] = v;  // a non-finite value is written as null (JSON has no NaN)
  return o;
}

// An evaluation's number map; null (a non-finite value when written) reads as absent.
std::map<std::string, double> readNumberMap(const json& j, const char* key, const std::string& source) {
  std::map<std::string, double> m;
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return m;
  if (!it->is_object()) throw Error(source, std::string("field '") + key + "' must be an object of numbers");
  for (auto e = it->begin(); e != it->end(); ++e) {
    if (e->is_number())
      m[e.key()] = e->get<double>();
    else if (!e->is_null())
      throw Error(source, std::string("field '") + key + "." + e.key() + "' must be a number");
  }
  return m;
}

template <class T>
T readScalar(const json& j, const char* key, T fallback, const std::string& source) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return fallback;
  if constexpr (std::is_same_v<T, std::string>) {
    if (!it->is_string()) throw Error(source, std::string("field '") + key + "' must be a string");
  } else {
    if (!it->is_number()) throw Error(source, std::string("field '") + key + "' must be a number");
  }
  return it->get<T>();
}

json parseObject(const std::string& text, const std::string& source, const char* what) {
  json j = json::parse(text, nullptr, false);
  if (!j.is_object()) throw Error(source, std::string("not ") + what + " (a JSON object)");
  return j;
}

}  // namespace

// --- Evaluation ---

json evaluationToJsonValue(const Evaluation& e, const std::string& evaluatorName, const std::string& shape) {
  json j;
  if (!evaluatorName.empty()) j["evaluator"] = evaluatorName;
  if (!shape.empty()) j["shape"] = shape;
  j["status"] = e.ok() ? "done" : "failed";
  j["objectives"] = numberMap(e.objectives);
  j["diagnostics"] = numberMap(e.diagnostics);
  if (!e.reason.empty()) j["reason"] = e.reason;
  if (!e.note.empty()) j["note"] = e.note;
  j["seconds"] = e.seconds;
  j["work_dir"] = e.workDir;
  if (!e.startedFrom.empty()) j["started_from"] = e.startedFrom;
  return j;
}

std::string evaluationToJson(const Evaluation& e, const std::string& evaluatorName, const std::string& shape) {
  return evaluationToJsonValue(e, evaluatorName, shape).dump(2) + "\n";
}

Evaluation evaluationFromJsonValue(const json& j, const std::string& source) {
  if (!j.is_object() || !j.contains("status")) throw Error(source, "not an evaluation result (JSON with \"status\")");
  if (!j["status"].is_string()) throw Error(source, "field 'status' must be a string (done or failed)");
  Evaluation e;
  // Anything but "done" is a failure: a result that cannot say it succeeded did not.
  e.status = j["status"].get<std::string>() == "done" ? Evaluation::Status::Done : Evaluation::Status::Failed;
  e.objectives = readNumberMap(j, "objectives", source);
  e.diagnostics = readNumberMap(j, "diagnostics", source);
  e.reason = readScalar<std::string>(j, "reason", "", source);
  e.note = readScalar<std::string>(j, "note", "", source);
  e.seconds = readScalar<double>(j, "seconds", 0.0, source);
  e.workDir = readScalar<std::string>(j, "work_dir", "", source);
  e.startedFrom = readScalar<std::string>(j, "started_from", "", source);
  if (!e.ok() && e.reason.empty()) e.reason = "failed (no reason given)";
  return e;
}

Evaluation evaluationFromJson(const std::string& text, const std::string& source) {
  json j = json::parse(text, nullptr, false);
  return evaluationFromJsonValue(j, source);
}

// --- EvaluatorSpec ---

json evaluatorSpecToJsonValue(const EvaluatorSpec& spec) {
  json j;
  j["kind"] = spec.kind;
  j["case"] = spec.flowCase;
  j["objectives"] = json::array();
  for (const auto& o : spec.objectives) j["objectives"].push_back(formatObjective(o));
  j["timeout_seconds"] = spec.timeoutSeconds;
  Writer w{j};
  specSections(w, spec);
  return j;
}

std::string evaluatorSpecToJson(const EvaluatorSpec& spec) { return evaluatorSpecToJsonValue(spec).dump(2) + "\n"; }

EvaluatorSpec evaluatorSpecFromJsonValue(const json& j, const std::string& source) {
  if (!j.is_object()) throw Error(source, "not an evaluator spec (a JSON object)");
  EvaluatorSpec spec;
  Reader r{j, "", source};
  std::vector<std::string> objectives;
  r("kind", spec.kind);
  r("case", spec.flowCase);
  r("objectives", objectives);
  r("timeout_seconds", spec.timeoutSeconds);
  specSections(r, spec);
  r.refuseUnknown();
  for (const auto& o : objectives) spec.objectives.push_back(parseObjective(o));
  checkEvaluatorKind(spec);
  return spec;
}

EvaluatorSpec evaluatorSpecFromJson(const std::string& text, const std::string& source) {
  return evaluatorSpecFromJsonValue(parseObject(text, source, "an evaluator spec"), source);
}

}  // namespace lm
