// Geometric and command evaluators, name=value parsing, the process runner.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "flow_test_util.h"
#include "levelmorph/error.h"
#include "levelmorph/objectives.h"

namespace lm {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

GeometricOptions geo(std::vector<std::string> objectives) {
  GeometricOptions o;
  o.objectives = std::move(objectives);
  return o;
}

std::string boxStl(const std::string& dir, const char* name, Vec3 lo, Vec3 hi) {
  const std::string p = dir + "/" + name;
  writeStl(p, test::boxMesh(lo, hi));
  return p;
}

TEST(GeometricEvaluator, BoxValuesAreAnalytic) {
  const std::string dir = test::tempDir("geo_box");
  const std::string box = boxStl(dir, "b.stl", {0, 0, 0}, {2, 1, 1});
  GeometricEvaluator g(geo({"volume", "area", "compactness", "sphericity"}));
  EXPECT_EQ(g.objectiveNames(), (std::vector<std::string>{"volume", "area", "compactness", "sphericity"}));
  const Evaluation e = g.evaluate(box, dir, 0);
  ASSERT_TRUE(e.ok()) << e.reason;
  EXPECT_NEAR(e.objectives.at("volume"), 2, 1e-12);
  EXPECT_NEAR(e.objectives.at("area"), 10, 1e-12);
  EXPECT_NEAR(e.objectives.at("compactness"), 0.2, 1e-12);
  EXPECT_NEAR(e.objectives.at("sphericity"), std::cbrt(kPi) * std::pow(12.0, 2.0 / 3.0) / 10, 1e-12);
}

TEST(GeometricEvaluator, SphereFromLevelmorph) {
  const std::string dir = test::tempDir("geo_sphere");
  const std::string s = test::levelmorphStl("sphere:r=0.5", 64, dir + "/s.stl");
  GeometricEvaluator g(geo({"volume", "compactness", "sphericity"}));
  const Evaluation e = g.evaluate(s, dir, 0);
  ASSERT_TRUE(e.ok()) << e.reason;
  EXPECT_NEAR(e.objectives.at("volume"), kPi / 6, 0.01 * kPi / 6);
  EXPECT_NEAR(e.objectives.at("compactness"), 0.5 / 3, 0.002);
  EXPECT_NEAR(e.objectives.at("sphericity"), 1, 0.01);
}

TEST(GeometricEvaluator, DistanceToAReference) {
  const std::string dir = test::tempDir("geo_ref");
  const std::string a = boxStl(dir, "a.stl", {0, 0, 0}, {1, 1, 1});
  const std::string b = boxStl(dir, "b.stl", {0, 0, 0}, {1.2, 1, 1});  // xor = 0.2; mean distance known
  GeometricOptions o;
  o.objectives = {"symmetric_difference", "mean_distance"};
  o.reference = b;
  o.resolution = 120;
  GeometricEvaluator g(o);
  const Evaluation same = g.evaluate(b, dir, 0);
  ASSERT_TRUE(same.ok()) << same.reason;
  EXPECT_NEAR(same.objectives.at("symmetric_difference"), 0, 1e-12);
  EXPECT_NEAR(same.objectives.at("mean_distance"), 0, 1e-12);
  const Evaluation e = g.evaluate(a, dir, 0);
  ASSERT_TRUE(e.ok()) << e.reason;
  EXPECT_NEAR(e.objectives.at("symmetric_difference"), 0.2, 0.02);
}

TEST(GeometricEvaluator, MeanDistanceBetweenConcentricSpheres) {
  const std::string dir = test::tempDir("geo_spheres");
  writeStl(dir + "/a.stl", test::uvSphere(0.5, {0, 0, 0}, 20000));
  writeStl(dir + "/b.stl", test::uvSphere(0.6, {0, 0, 0}, 20000));
  GeometricOptions o = geo({"mean_distance", "symmetric_difference"});
  o.reference = dir + "/b.stl";
  const Evaluation e = GeometricEvaluator(o).evaluate(dir + "/a.stl", dir, 0);
  ASSERT_TRUE(e.ok()) << e.reason;
  EXPECT_NEAR(e.objectives.at("mean_distance"), 0.1, 0.002);  // 0.1 both ways
  const double shell = 4.0 / 3.0 * kPi * (0.216 - 0.125);
  EXPECT_NEAR(e.objectives.at("symmetric_difference"), shell, 0.05 * shell);
}

TEST(GeometricEvaluator, BadConfigurationThrowsBadShapeFails) {
  EXPECT_THROW(GeometricEvaluator(geo({"weight"})), Error);
  EXPECT_THROW(GeometricEvaluator(geo({"mean_distance"})), Error);  // no reference
  GeometricEvaluator g(geo({"volume"}));
  const std::string dir = test::tempDir("geo_bad");
  std::ofstream(dir + "/bad.stl") << "solid x\n garbage\n";
  const Evaluation e = g.evaluate(dir + "/bad.stl", dir, 0);
  EXPECT_FALSE(e.ok());
  EXPECT_FALSE(e.reason.empty());
}

TEST(NameValueLines, NumbersOnlyLastWins) {
  const auto v = parseNameValueLines("cd=0.5\nnoise line\n eta = 0.31 \ncd=0.45\nbad=abc\nx y=3\n=4\nmdot=1.2e-3\n");
  EXPECT_EQ(v.size(), 3u);
  EXPECT_DOUBLE_EQ(v.at("cd"), 0.45);
  EXPECT_DOUBLE_EQ(v.at("eta"), 0.31);
  EXPECT_DOUBLE_EQ(v.at("mdot"), 1.2e-3);
}

TEST(CommandEvaluator, StdoutValuesAndShapeArgument) {
  const std::string dir = test::tempDir("cmd_ok");
  const std::string shape = boxStl(dir, "s.stl", {0, 0, 0}, {1, 1, 1});
  fs::create_directories(dir + "/w");
  CommandEvaluator c({"test -f \"$1\" && test \"$1\" = \"$LM_SHAPE\" && echo cd=0.42 && echo extra=7 && pwd > where",
                      {"cd"},
                      30});
  const Evaluation e = c.evaluate(shape, dir + "/w", 5);
  ASSERT_TRUE(e.ok()) << e.reason;
  EXPECT_DOUBLE_EQ(e.objectives.at("cd"), 0.42);
  EXPECT_EQ(e.objectives.count("extra"), 0u);
  EXPECT_DOUBLE_EQ(e.diagnostics.at("extra"), 7);
  EXPECT_TRUE(fs::exists(dir + "/w/where"));  // ran in the work folder
}

TEST(CommandEvaluator, ResultsJsonWins) {
  const std::string dir = test::tempDir("cmd_json");
  const std::string shape = boxStl(dir, "s.stl", {0, 0, 0}, {1, 1, 1});
  CommandEvaluator c({"echo cd=9; echo '{\"objectives\": {\"cd\": 0.3, \"cl\": 0.1}}' > results.json", {}, 30});
  const Evaluation e = c.evaluate(shape, dir, 0);
  ASSERT_TRUE(e.ok()) << e.reason;
  EXPECT_DOUBLE_EQ(e.objectives.at("cd"), 0.3);
  EXPECT_DOUBLE_EQ(e.objectives.at("cl"), 0.1);
}

TEST(CommandEvaluator, FailuresCarryTheirReason) {
  const std::string dir = test::tempDir("cmd_fail");
  const std::string shape = boxStl(dir, "s.stl", {0, 0, 0}, {1, 1, 1});
  auto run = [&](const std::string& cmd, std::vector<std::string> names = {}, double timeout = 30) {
    const std::string w = dir + "/w" + std::to_string(std::hash<std::string>{}(cmd));
    fs::create_directories(w);
    return CommandEvaluator({cmd, names, timeout}).evaluate(shape, w, 0);
  };
  Evaluation e = run("echo first >&2; echo 'mesh exploded' >&2; exit 3");
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("status 3"), std::string::npos) << e.reason;
  EXPECT_NE(e.reason.find("mesh exploded"), std::string::npos) << e.reason;
  e = run("echo hello");
  EXPECT_NE(e.reason.find("no values"), std::string::npos) << e.reason;
  e = run("echo eta=1", {"cd"});
  EXPECT_NE(e.reason.find("'cd'"), std::string::npos) << e.reason;
  e = run("echo '{broken' > results.json");
  EXPECT_NE(e.reason.find("results.json"), std::string::npos) << e.reason;
  const auto t0 = std::chrono::steady_clock::now();
  e = run("sleep 30 & sleep 30; echo cd=1", {}, 0.5);  // the background child dies with the group
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("timeout"), std::string::npos) << e.reason;
  EXPECT_LT(s, 10);
}

TEST(RunProcess, ExitSignalAndTimeout) {
  const std::string dir = test::tempDir("proc");
  ProcessResult r = runProcess({"/bin/sh", "-c", "echo hi; exit 4"}, dir, dir + "/log", 10);
  EXPECT_EQ(r.exitCode, 4);
  EXPECT_EQ(test::slurp(dir + "/log"), "hi\n");
  r = runProcess({"/bin/sh", "-c", "kill -FPE $$"}, dir, dir + "/log2", 10);
  EXPECT_EQ(r.signal, 8);
  r = runProcess({"/bin/sh", "-c", "sleep 20"}, dir, dir + "/log3", 0.3);
  EXPECT_TRUE(r.timedOut);
  EXPECT_LT(r.seconds, 5);
  r = runProcess({"no-such-program-xyz"}, dir, dir + "/log4", 10);
  EXPECT_EQ(r.exitCode, 127);
  r = runProcess({"/bin/sh", "-c", "echo $LM_X"}, dir, dir + "/log5", 10, {"LM_X=42"});
  EXPECT_EQ(test::slurp(dir + "/log5"), "42\n");
}

}  // namespace
}  // namespace lm
