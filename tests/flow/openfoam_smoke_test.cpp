// One tiny OpenFOAM case end to end (a few thousand cells, a few seconds), and a mesh of the wrong
// region. Needs Debian's openfoam (scripts/setup installs it).
#include <gtest/gtest.h>

#include <filesystem>

#include "flow_test_util.h"
#include "levelmorph/openfoam.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

OpenFoamOptions tiny() {
  OpenFoamOptions o = test::tinyCase(300);
  o.backgroundCells = 2;
  return o;
}

void requireFoam() {
  try {
    requireOpenFoam(tiny());
  } catch (const std::exception& e) {
    FAIL() << e.what() << " -- the flow tests need OpenFOAM: run scripts/setup";
  }
}

TEST(OpenFoamSmoke, TinySphereEndToEnd) {
  requireFoam();
  const std::string dir = test::tempDir("of_smoke");
  const std::string stl = test::levelmorphStl("sphere:r=0.5", 32, dir + "/sphere.stl");
  fs::create_directories(dir + "/case");
  OpenFoamDragEvaluator ev(tiny());
  EXPECT_EQ(ev.name(), "openfoam:drag:re=50:laminar:mesh=2/2/1/1:domain=2/4/1.5:it=60");
  const Evaluation e = ev.evaluate(stl, dir + "/case", 0);
  ASSERT_TRUE(e.ok()) << e.reason;
  const double cd = e.objectives.at("cd");
  EXPECT_GT(cd, 0.5);  // a coarse laminar Re=50 sphere: Schiller-Naumann gives 1.5
  EXPECT_LT(cd, 4);
  EXPECT_GT(e.diagnostics.at("cells"), 500);
  EXPECT_EQ(e.diagnostics.at("iterations"), 60);
  EXPECT_GT(e.diagnostics.at("layer_coverage"), 0);
  EXPECT_NEAR(e.diagnostics.at("frontal_area"), 0.785, 0.02);
  // The case is kept and can be rerun by hand.
  for (const char* f : {"Allrun", "log.snappyHexMesh", "log.checkMesh", "log.simpleFoam", "evaluation.json",
                        "constant/polyMesh/boundary", "60/U", "postProcessing/forceCoeffs/0/coefficient.dat"})
    EXPECT_TRUE(fs::exists(dir + "/case/" + f)) << f;
  EXPECT_GE(e.diagnostics.at("wall_disturbance"), -0.5);
}

TEST(OpenFoamSmoke, WrongRegionIsAFailedEvaluation) {
  requireFoam();
  const std::string dir = test::tempDir("of_wrong");
  const std::string stl = test::levelmorphStl("sphere:r=0.5", 32, dir + "/sphere.stl");
  fs::create_directories(dir + "/case");
  OpenFoamOptions o = tiny();
  o.locationInMesh = Vec3{0.0123, 0.0234, 0.0345};  // inside the sphere: snappyHexMesh keeps the inside
  const Evaluation e = runDragCase(stl, dir + "/case", o);
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("wrong region"), std::string::npos) << e.reason;
  EXPECT_TRUE(fs::exists(dir + "/case/log.snappyHexMesh"));  // kept for inspection
  EXPECT_FALSE(fs::exists(dir + "/case/log.simpleFoam"));
}

TEST(OpenFoamSmoke, TimeoutKillsAndFails) {
  requireFoam();
  const std::string dir = test::tempDir("of_timeout");
  const std::string stl = test::levelmorphStl("sphere:r=0.5", 32, dir + "/sphere.stl");
  fs::create_directories(dir + "/case");
  OpenFoamOptions o = tiny();
  o.iterations = 100000;
  o.timeoutSeconds = 4;
  const Evaluation e = runDragCase(stl, dir + "/case", o);
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("timeout"), std::string::npos) << e.reason;
  EXPECT_LT(e.seconds, 20);
}

}  // namespace
}  // namespace lm
