// The evaluator spec: objective parser, factory and its errors (named by field), and the spec's JSON codec.
#include "levelmorph/evaluator_spec.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "flow_test_util.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluation_json.h"

namespace lm {
namespace {

using nlohmann::json;

// The source of the lm::Error `f` throws ("" when it throws none).
template <class F>
std::string errorSource(F&& f, std::string* problem = nullptr) {
  try {
    f();
  } catch (const Error& e) {
    if (problem) *problem = e.problem();
    return e.source();
  }
  return "";
}

TEST(ParseObjective, NamesAndDirections) {
  EXPECT_EQ(parseObjective("cd"), (ObjectiveSpec{"cd", false}));
  EXPECT_EQ(parseObjective("cd:min"), (ObjectiveSpec{"cd", false}));
  EXPECT_EQ(parseObjective("eta:max"), (ObjectiveSpec{"eta", true}));
  EXPECT_EQ(parseObjective("a:b:max"), (ObjectiveSpec{"a:b", true}));  // the direction after the last ':'
  for (const ObjectiveSpec& o : {ObjectiveSpec{"cd", false}, ObjectiveSpec{"eta", true}, ObjectiveSpec{"a:b", true}})
    EXPECT_EQ(parseObjective(formatObjective(o)), o);
  EXPECT_EQ(formatObjective({"cd", false}), "cd:min");
}

TEST(ParseObjective, BadInputNamesTheFieldAndTheSyntax) {
  for (const char* bad : {"cd:up", "cd:", ":max", "", "a:b", "cd:MAX"}) {
    std::string problem;
    EXPECT_EQ(errorSource([&] { parseObjective(bad); }, &problem), "objectives") << bad;
    EXPECT_NE(problem.find("NAME:min or NAME:max"), std::string::npos) << problem;
  }
}

TEST(ParseObjective, Lists) {
  EXPECT_TRUE(parseObjectiveList("").empty());
  const auto l = parseObjectiveList("volume:max,area");
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0], (ObjectiveSpec{"volume", true}));
  EXPECT_EQ(l[1], (ObjectiveSpec{"area", false}));
  for (const char* bad : {"volume,,area", "volume,", ",volume", "volume:up,area"})
    EXPECT_EQ(errorSource([&] { parseObjectiveList(bad); }), "objectives") << bad;
}

// A spec with every field away from its default.
EvaluatorSpec everyFieldSet() {
  EvaluatorSpec s;
  s.kind = "openfoam";
  s.flowCase = "drag";
  s.objectives = {{"cd", false}, {"cl", true}};
  s.timeoutSeconds = 77;
  s.geometric.objectives = {"area", "mean_distance"};
  s.geometric.reference = "/ref/part.stl";
  s.geometric.resolution = 64;
  s.command.command = "./eval.sh --fast";
  s.command.objectives = {"eta"};
  s.command.timeoutSeconds = 12;
  OpenFoamOptions& o = s.openfoam;
  o.re = 2.5e5;
  o.laminar = true;
  o.turbulenceIntensity = 0.05;
  o.viscosityRatio = 3;
  o.refArea = 0.25;
  o.refLength = 0.75;
  o.domain = {4.5, 9.5, 3.25};
  o.backgroundCells = 3;
  o.surfaceLevel = 4;
  o.wakeLevel = 3;
  o.wakeLength = 5;
  o.wakeWidth = 2;
  o.layers = 5;
  o.layerExpansion = 1.3;
  o.finalLayerThickness = 0.4;
  o.relaxedLayerQuality = false;
  o.featureAngle = 120;
  o.locationInMesh = Vec3{1.5, -2, 0.125};
  o.iterations = 900;
  o.doubleIfNotConverged = false;
  o.stopWhenConverged = false;
  o.minIterations = 500;
  o.warmMinIterations = 220;
  o.warmStart = false;
  o.placements = 3;
  o.averageWindow = 150;
  o.cdTolerance = 0.01;
  o.cdDrift = 0.5;
  o.simplec = false;
  o.relaxU = 0.6;
  o.relaxP = 0.2;
  o.relaxTurbulence = 0.5;
  o.np = 4;
  o.timeoutSeconds = 1800;
  o.foamDir = "/opt/openfoam";
  FilmCoolingOptions& f = s.filmCooling;
  f.geometry = {2e-3, 30, 4, 3.5, 12, 30, 6, 4, 1.5, 3, 0.4, 12};
  f.conditions = {1500, 12e5, 650, 12.5e5, 2e4, 0.02, 20, 0.8};
  f.mesh = {5, 16, 10, 3, 4, 2, 12, 1.25, 2, 3, 4, 0.75, 1, 2, 0.5, 0.8};
  f.iterations = 1500;
  f.minIterations = 400;
  f.warmMinIterations = 150;
  f.warmStart = false;
  f.doubleIfNotConverged = false;
  f.simplec = false;
  f.averageWindow = 250;
  f.tolerance = 0.005;
  f.etaAbsoluteTolerance = 0.002;
  f.drift = 0.4;
  f.swing = 1.5;
  f.blowingRatioTolerance = 0.05;
  f.maxPressureCorrections = 5;
  f.np = 8;
  f.timeoutSeconds = 7200;
  f.foamDir = "/opt/of";
  return s;
}

// Every leaf of `a` (a JSON object tree) differs from the same leaf of `b`; both have the same keys.
void expectEveryLeafDiffers(const json& a, const json& b, const std::string& path = "") {
  ASSERT_EQ(a.type(), b.type()) << path;
  if (a.is_object()) {
    ASSERT_EQ(a.size(), b.size()) << path;
    for (auto it = a.begin(); it != a.end(); ++it) {
      ASSERT_TRUE(b.contains(it.key())) << path + it.key();
      if (path.empty() && (it.key() == "kind" || it.key() == "case")) continue;  // openfoam drag is one kind
      expectEveryLeafDiffers(it.value(), b[it.key()], path + it.key() + ".");
    }
  } else {
    EXPECT_NE(a, b) << "field " << path << " is not set by the test (or not written)";
  }
}

TEST(EvaluatorSpecJson, RoundTripsEveryField) {
  const EvaluatorSpec s = everyFieldSet();
  const json j = evaluatorSpecToJsonValue(s);
  json defaults = evaluatorSpecToJsonValue(EvaluatorSpec{});
  defaults["openfoam"]["location_in_mesh"] = json::array({0, 0, 0});  // null by default; compare as a point
  expectEveryLeafDiffers(j, defaults);

  const EvaluatorSpec r = evaluatorSpecFromJson(evaluatorSpecToJson(s), "spec.json");
  EXPECT_EQ(evaluatorSpecToJsonValue(r), j);
  // A few fields read back directly, so the test does not only trust the writer.
  EXPECT_EQ(r.kind, "openfoam");
  EXPECT_EQ(r.objectives, s.objectives);
  EXPECT_EQ(r.timeoutSeconds, 77);
  EXPECT_EQ(r.geometric.objectives, s.geometric.objectives);
  EXPECT_EQ(r.command.command, s.command.command);
  EXPECT_EQ(r.openfoam.re, 2.5e5);
  EXPECT_EQ(r.openfoam.domain.lateral, 3.25);
  ASSERT_TRUE(r.openfoam.locationInMesh);
  EXPECT_EQ(r.openfoam.locationInMesh->z, 0.125);
  EXPECT_EQ(r.openfoam.np, 4);
  EXPECT_FALSE(r.openfoam.doubleIfNotConverged);
  EXPECT_FALSE(r.openfoam.stopWhenConverged);
  EXPECT_EQ(r.openfoam.minIterations, 500);
  EXPECT_EQ(r.openfoam.warmMinIterations, 220);
  EXPECT_FALSE(r.openfoam.warmStart);
  EXPECT_EQ(r.openfoam.placements, 3);
  EXPECT_EQ(r.filmCooling.warmMinIterations, 150);
  EXPECT_FALSE(r.filmCooling.warmStart);
  EXPECT_FALSE(r.filmCooling.simplec);
  EXPECT_FALSE(r.openfoam.simplec);
  EXPECT_EQ(r.openfoam.foamDir, "/opt/openfoam");
  EXPECT_EQ(j["objectives"], json({"cd:min", "cl:max"}));
}

TEST(EvaluatorSpecJson, MissingFieldsAreDefaults) {
  const EvaluatorSpec r = evaluatorSpecFromJson(R"({"kind": "openfoam", "openfoam": {"re": 500}})", "s");
  const EvaluatorSpec d;
  EXPECT_EQ(r.kind, "openfoam");
  EXPECT_EQ(r.flowCase, "drag");
  EXPECT_EQ(r.openfoam.re, 500);
  EXPECT_EQ(r.openfoam.iterations, d.openfoam.iterations);
  EXPECT_EQ(r.openfoam.domain.upstream, d.openfoam.domain.upstream);
  EXPECT_FALSE(r.openfoam.locationInMesh);
  EXPECT_EQ(r.geometric.objectives, d.geometric.objectives);
  EXPECT_EQ(evaluatorSpecFromJson("{}", "s").kind, "geometric");
}

TEST(EvaluatorSpecJson, BadFieldsAreNamed) {
  auto source = [](const std::string& text) { return errorSource([&] { evaluatorSpecFromJson(text, "job.json"); }); };
  EXPECT_EQ(source(R"({"kind": "wind-tunnel"})"), "kind");
  EXPECT_EQ(source(R"({"kind": "openfoam", "case": "lift"})"), "case");
  EXPECT_EQ(source(R"({"kind": 3})"), "kind");
  EXPECT_EQ(source(R"({"objectives": ["cd:up"]})"), "objectives");
  EXPECT_EQ(source(R"({"objectives": "cd"})"), "objectives");
  EXPECT_EQ(source(R"({"timeout": 5})"), "timeout");
  EXPECT_EQ(source(R"({"openfoam": {"rey": 5}})"), "openfoam.rey");
  EXPECT_EQ(source(R"({"openfoam": {"re": "high"}})"), "openfoam.re");
  EXPECT_EQ(source(R"({"openfoam": {"iterations": 1.5}})"), "openfoam.iterations");
  EXPECT_EQ(source(R"({"openfoam": {"laminar": 1}})"), "openfoam.laminar");
  EXPECT_EQ(source(R"({"openfoam": {"domain": {"lateral": "wide"}}})"), "openfoam.domain.lateral");
  EXPECT_EQ(source(R"({"openfoam": {"domain": 3}})"), "openfoam.domain");
  EXPECT_EQ(source(R"({"openfoam": {"location_in_mesh": [1, 2]}})"), "openfoam.location_in_mesh");
  EXPECT_EQ(source(R"({"openfoam": []})"), "openfoam");
  EXPECT_EQ(source(R"({"geometric": {"objectives": ["volume", 2]}})"), "geometric.objectives");
  EXPECT_EQ(source(R"({"command": {"timeout_seconds": true}})"), "command.timeout_seconds");
  EXPECT_EQ(source("[1, 2]"), "job.json");
  EXPECT_EQ(source("{not json"), "job.json");
  std::string problem;
  errorSource([&] { evaluatorSpecFromJson(R"({"openfoam": {"rey": 5}})", "job.json"); }, &problem);
  EXPECT_NE(problem.find("job.json"), std::string::npos) << problem;
}

TEST(MakeEvaluator, BuildsEachKindFromTheSpec) {
  EXPECT_EQ(evaluatorKinds(), (std::vector<std::string>{"geometric", "openfoam", "command"}));
  EXPECT_EQ(openFoamCases(), (std::vector<std::string>{"drag", "film-cooling"}));
  EvaluatorSpec g;
  EXPECT_EQ(makeEvaluator(g)->objectiveNames(), (std::vector<std::string>{"volume"}));  // the kind's default
  g.objectives = {{"area", true}, {"volume", false}};
  auto ge = makeEvaluator(g);
  EXPECT_EQ(ge->objectiveNames(), (std::vector<std::string>{"area", "volume"}));
  EXPECT_EQ(ge->name(), "geometric:area,volume");
  // The same spec through JSON builds the same evaluator.
  EXPECT_EQ(makeEvaluator(evaluatorSpecFromJson(evaluatorSpecToJson(g), "s"))->name(), ge->name());

  EvaluatorSpec c;
  c.kind = "command";
  c.command.command = "echo eta=0.5";
  c.objectives = {{"eta", true}};
  c.timeoutSeconds = 20;
  auto ce = makeEvaluator(c);
  EXPECT_EQ(ce->name(), "command:echo eta=0.5");
  EXPECT_EQ(ce->objectiveNames(), (std::vector<std::string>{"eta"}));
  const std::string dir = test::tempDir("spec_command");
  writeStl(dir + "/b.stl", test::boxMesh({0, 0, 0}, {1, 1, 1}));
  const Evaluation e = ce->evaluate(dir + "/b.stl", dir, 0);
  ASSERT_TRUE(e.ok()) << e.reason;
  EXPECT_EQ(e.objectives.at("eta"), 0.5);
}

TEST(MakeEvaluator, OpenFoamDragCarriesTheOptionsAndTimeout) {
  EvaluatorSpec s;
  s.kind = "openfoam";
  s.openfoam.re = 2e4;
  s.openfoam.iterations = 250;
  s.timeoutSeconds = 99;
  try {
    requireOpenFoam(s.openfoam);
  } catch (const Error&) {
    GTEST_SKIP() << "OpenFOAM is not installed";
  }
  auto ev = makeEvaluator(s);
  auto* drag = dynamic_cast<OpenFoamDragEvaluator*>(ev.get());
  ASSERT_NE(drag, nullptr);
  EXPECT_EQ(drag->options().timeoutSeconds, 99);
  EXPECT_EQ(drag->options().iterations, 250);
  EXPECT_EQ(ev->name(), OpenFoamDragEvaluator(drag->options()).name());
  EXPECT_EQ(ev->objectiveNames(), (std::vector<std::string>{"cd"}));
}

TEST(MakeEvaluator, ErrorsNameTheField) {
  auto source = [](const EvaluatorSpec& s) { return errorSource([&] { makeEvaluator(s); }); };
  EvaluatorSpec s;
  s.kind = "wind-tunnel";
  EXPECT_EQ(source(s), "kind");
  s.kind = "openfoam";
  s.flowCase = "lift";
  EXPECT_EQ(source(s), "case");

  EvaluatorSpec g;
  g.objectives = {{"weight", false}};
  EXPECT_EQ(source(g), "objectives");
  g.objectives = {{"mean_distance", false}};
  EXPECT_EQ(source(g), "reference");
  g.objectives = {};
  g.geometric.resolution = 4;
  EXPECT_EQ(source(g), "resolution");

  EvaluatorSpec c;
  c.kind = "command";
  EXPECT_EQ(source(c), "command");
  c.command.command = "true";
  c.command.timeoutSeconds = 0;
  EXPECT_EQ(source(c), "timeout_seconds");

  // The OpenFOAM settings are checked before the installation, so these hold without OpenFOAM.
  auto foam = [&](auto set) {
    EvaluatorSpec f;
    f.kind = "openfoam";
    set(f);
    return source(f);
  };
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.re = 0; }), "re");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.iterations = 0; }), "iterations");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.np = 0; }), "np");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.backgroundCells = 1; }), "background_cells");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.averageWindow = 0; }), "average_window");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.domain.lateral = -1; }), "domain.lateral");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.timeoutSeconds = 0; }), "timeout_seconds");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.minIterations = -1; }), "min_iterations");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.warmMinIterations = -1; }), "warm_min_iterations");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.placements = 0; }), "placements");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.featureAngle = 181; }), "feature_angle");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.placements = 65; }), "placements");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.cdTolerance = 0; }), "cd_tolerance");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.cdDrift = 0; }), "cd_drift");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.openfoam.cdDrift = 1.5; }), "cd_drift");
  EXPECT_EQ(foam([](EvaluatorSpec& f) { f.objectives = {{"volume", false}}; }), "objectives");
}

TEST(MeshPreset, UnknownPresetNamesTheField) {
  OpenFoamOptions o;
  EXPECT_EQ(errorSource([&] { applyMeshPreset(o, "fine-ish"); }), "mesh");
}

}  // namespace
}  // namespace lm

namespace lm {
namespace {

TEST(MakeEvaluator, FilmCoolingCarriesItsOptionsAndRefusesOtherObjectives) {
  EvaluatorSpec s;
  s.kind = "openfoam";
  s.flowCase = "film-cooling";
  s.filmCooling.iterations = 777;
  s.filmCooling.geometry.inclinationDeg = 30;
  s.timeoutSeconds = 99;
  const auto ev = makeEvaluator(s);
  EXPECT_EQ(ev->objectiveNames(), (std::vector<std::string>{"eta", "mdot"}));
  EXPECT_NE(ev->name().find("openfoam:film-cooling:"), std::string::npos) << ev->name();
  EXPECT_NE(ev->name().find(":a=30:"), std::string::npos) << ev->name();
  EXPECT_NE(ev->name().find(":it=777"), std::string::npos) << ev->name();
  const auto& fc = dynamic_cast<const FilmCoolingEvaluator&>(*ev).options();
  EXPECT_EQ(fc.timeoutSeconds, 99);
  // Through JSON, the same evaluator.
  EXPECT_EQ(makeEvaluator(evaluatorSpecFromJson(evaluatorSpecToJson(s), "s"))->name(), ev->name());
  s.objectives = {{"cd", false}};
  try {
    makeEvaluator(s);
    ADD_FAILURE() << "cd accepted for film cooling";
  } catch (const Error& e) {
    EXPECT_EQ(e.source(), "objectives");
  }
  s.objectives = {{"eta", true}};
  s.filmCooling.geometry.pitchOverD = 1;
  try {
    makeEvaluator(s);
    ADD_FAILURE() << "P/D 1 accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.source(), "pitch");
  }
}

}  // namespace
}  // namespace lm
