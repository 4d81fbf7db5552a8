// One tiny OpenFOAM case end to end (a few thousand cells, a few seconds), and a mesh of the wrong
// region. Needs Debian's openfoam (scripts/setup installs it).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "flow_test_util.h"
#include "levelmorph/evaluation_json.h"
#include "levelmorph/frame_evaluation.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/morph_run.h"
#include "levelmorph/openfoam.h"
#include "morph_folder.h"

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
  EXPECT_EQ(ev.name(),
            "openfoam:drag:re=50:laminar:mesh=2/2/1/1:domain=2/4/1.5:it=60:layer_check=relaxed:simplec:avg=20");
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

  // Run again in the same folder (a requeued Slurm job, a script's work_dir used twice), with a later
  // solution of the first run left in it: the second run does not start from it, and the same shape gives
  // the same Cd (bit for bit: the same case from the same fields).
  fs::copy(dir + "/case/60", dir + "/case/1000", fs::copy_options::recursive);
  fs::create_directories(dir + "/case/processor0");
  const Evaluation again = ev.evaluate(stl, dir + "/case", 0);
  ASSERT_TRUE(again.ok()) << again.reason;
  EXPECT_EQ(again.objectives.at("cd"), cd);
  EXPECT_EQ(again.diagnostics.at("iterations"), 60);
  for (const char* f : {"1000", "processor0"}) EXPECT_FALSE(fs::exists(dir + "/case/" + f)) << f;
}

// Issue 15 on the tiny laminar case (seconds per run): a run told to stop once Cd's window criterion holds
// (past its floor) stops before its ceiling, and a warm start (the converged fields of a nearby shape
// mapped onto the new mesh) reaches the same Cd as a cold start in fewer iterations. Tolerance: the
// convergence criterion's own, cdTolerance (2%) of Cd: a converged result is only defined to within the
// spread it allows over the window, so a start may move it that much and no more.
TEST(OpenFoamSmoke, StopsOnConvergenceAndWarmStartsAgreeWithCold) {
  requireFoam();
  const std::string dir = test::tempDir("of_warm");
  const std::string s1 = test::levelmorphStl("sphere:r=0.5", 32, dir + "/s1.stl");
  const std::string s2 = test::levelmorphStl("box:size=0.85", 32, dir + "/s2.stl");  // the next shape
  OpenFoamOptions fixed = tiny();
  fixed.iterations = 200;
  fixed.stopWhenConverged = false;
  OpenFoamOptions stop = fixed;
  stop.stopWhenConverged = true;
  // Where Cd is read (the first count at which its criterion holds) does not depend on timing, but
  // whether the watcher, which polls the running solver, stops it before the ceiling does: a ceiling far
  // above where Cd settles (60-100 here) gives it time however loaded the machine.
  stop.iterations = 1000;
  stop.minIterations = 40;
  stop.warmMinIterations = 20;
  auto run = [&](const std::string& stl, const std::string& name, const OpenFoamOptions& o,
                 const std::string& from = {}) {
    fs::create_directories(dir + "/" + name);
    return runDragCase(stl, dir + "/" + name, o, from);
  };
  auto it = [](const Evaluation& e) { return e.diagnostics.at("iterations"); };
  const Evaluation a = run(s1, "fixed1", fixed), b = run(s1, "stop1", stop);
  ASSERT_TRUE(a.ok()) << a.reason;
  ASSERT_TRUE(b.ok()) << b.reason;
  EXPECT_EQ(it(a), 200);
  EXPECT_EQ(a.diagnostics.at("stopped_early"), 0);
  EXPECT_EQ(b.diagnostics.at("converged"), 1);
  EXPECT_EQ(b.diagnostics.at("stopped_early"), 1);
  EXPECT_GE(it(b), 40);
  EXPECT_LT(it(b), 200);
  EXPECT_LT(b.diagnostics.at("iterations_run"), 1000);
  EXPECT_NEAR(b.objectives.at("cd"), a.objectives.at("cd"), stop.cdTolerance * a.objectives.at("cd"));
  EXPECT_EQ(b.diagnostics.at("warm_start"), 0);
  EXPECT_TRUE(b.startedFrom.empty());

  // The next shape, cold (stopped on convergence) and warm from the first shape's stopped case.
  const Evaluation c = run(s2, "cold2", stop), w = run(s2, "warm2", stop, dir + "/stop1");
  ASSERT_TRUE(c.ok()) << c.reason;
  ASSERT_TRUE(w.ok()) << w.reason;
  EXPECT_EQ(w.diagnostics.at("warm_start"), 1);
  EXPECT_EQ(w.diagnostics.at("min_iterations"), 20);
  // The fields mapped are those of the last write at or before the iteration Cd is read at (every 20
  // iterations below a ceiling of 1000), wherever the solver stopped past it: the case keeps that one.
  const int kept = int(it(b)) / 20 * 20;
  EXPECT_GE(b.diagnostics.at("iterations_run"), kept);
  EXPECT_EQ(b.diagnostics.at("solution_time"), kept);
  std::vector<std::string> times;  // the case's solution folders: numbers above 0
  for (const auto& e : fs::directory_iterator(dir + "/stop1")) {
    const std::string n = e.path().filename().string();
    if (n.find_first_not_of("0123456789") == std::string::npos && n != "0") times.push_back(n);
  }
  EXPECT_EQ(times, std::vector<std::string>{std::to_string(kept)});
  EXPECT_EQ(w.startedFrom, fs::absolute(dir + "/stop1").string() + "/" + std::to_string(kept));
  EXPECT_TRUE(fs::exists(dir + "/warm2/log.mapFields"));
  EXPECT_EQ(w.diagnostics.at("converged"), 1);
  EXPECT_LT(it(w), it(c));
  EXPECT_NEAR(w.objectives.at("cd"), c.objectives.at("cd"), stop.cdTolerance * c.objectives.at("cd"));
  // Recorded with the evaluation.
  EXPECT_NE(test::slurp(dir + "/warm2/evaluation.json").find("\"started_from\""), std::string::npos);

  // A hint without a solution is no failure: the run starts cold and says so.
  OpenFoamOptions shortRun = stop;
  shortRun.iterations = 20;
  fs::create_directories(dir + "/empty");
  const Evaluation n = run(s2, "nohint", shortRun, dir + "/empty");
  ASSERT_TRUE(n.ok()) << n.reason;
  EXPECT_EQ(n.diagnostics.at("warm_start"), 0);
  EXPECT_TRUE(n.startedFrom.empty());
  EXPECT_NE(n.note.find("started cold"), std::string::npos) << n.note;
}

// Issue 15, the workflow: `levelmorph evaluate MORPH` on the tiny laminar case starts each frame from the
// previous frame's solved case, and the last frame's Cd matches its cold evaluation within the
// convergence tolerance (cdTolerance, 2 % of Cd: a converged result is only defined to within the spread
// the window criterion allows), in fewer iterations. With warm starts off (--cold-start) nothing is mapped.
TEST(OpenFoamSmoke, MorphFolderFramesStartFromThePreviousFrame) {
  requireFoam();
  MorphOutput out;
  out.dir = test::morphFolder(test::tempDir("of_warm_morph") + "/m", Solid::sphere(0.5), Solid::box({0.85, 0.85, 0.85}),
                              3, 32);
  EvaluatorSpec spec;
  spec.kind = "openfoam";
  spec.openfoam = tiny();
  spec.openfoam.iterations = 200;
  spec.openfoam.minIterations = 40;
  spec.openfoam.warmMinIterations = 20;
  FrameEvaluationOptions fo;
  const MorphFolderEvaluation warm = evaluateMorphFolder(out.dir, makeEvaluator(spec), spec, fo);
  ASSERT_EQ(warm.frames.size(), 3u);
  for (const auto& f : warm.frames) ASSERT_TRUE(f.evaluation.ok()) << f.stl << ": " << f.evaluation.reason;
  const Evaluation& w = warm.frames[2].evaluation;
  EXPECT_EQ(warm.frames[0].evaluation.diagnostics.at("warm_start"), 0);
  EXPECT_EQ(warm.frames[1].evaluation.diagnostics.at("warm_start"), 1);
  EXPECT_EQ(w.diagnostics.at("warm_start"), 1);
  EXPECT_EQ(w.startedFrom.rfind(fs::absolute(warm.workDir + "/frame_001").string() + "/", 0), 0u) << w.startedFrom;

  // The last frame cold, with warm starts off.
  spec.openfoam.warmStart = false;
  fo.workDir = test::tempDir("of_warm_morph_cold");
  fo.every = 2;  // frames 0 and 2
  const MorphFolderEvaluation cold = evaluateMorphFolder(out.dir, makeEvaluator(spec), spec, fo);
  ASSERT_EQ(cold.frames.size(), 2u);
  const Evaluation& c = cold.frames[1].evaluation;
  ASSERT_TRUE(c.ok()) << c.reason;
  EXPECT_EQ(c.diagnostics.at("warm_start"), 0);
  EXPECT_TRUE(c.startedFrom.empty());
  EXPECT_FALSE(fs::exists(cold.workDir + "/frame_002/log.mapFields"));
  std::printf("frame 2: cold cd=%.5f in %.0f iterations; warm from frame 1 cd=%.5f in %.0f\n", c.objectives.at("cd"),
              c.diagnostics.at("iterations"), w.objectives.at("cd"), w.diagnostics.at("iterations"));
  EXPECT_EQ(w.diagnostics.at("converged"), 1);
  EXPECT_LT(w.diagnostics.at("iterations"), c.diagnostics.at("iterations"));
  EXPECT_NEAR(w.objectives.at("cd"), c.objectives.at("cd"), spec.openfoam.cdTolerance * c.objectives.at("cd"));
}

// Averaging over placements of the flow mesh on the tiny laminar case: Cd is the mean of the placements',
// their meshes are moved a quarter and three quarters of a surface cell (placementPhase for K = 2),
// placement 1 starts from placement 0's fields, and it reads the Cd its own cold run reads, within the
// convergence tolerance (cdTolerance, 2 % of Cd: a converged result is defined only to within the spread
// its window allows). A rerun in the same folder with one placement leaves no stale placement behind.
TEST(OpenFoamSmoke, PlacementsAverageMovedMeshesEachStartedFromTheLast) {
  requireFoam();
  const std::string dir = test::tempDir("of_placements");
  const std::string stl = test::levelmorphStl("sphere:r=0.5", 32, dir + "/s.stl");
  OpenFoamOptions o = tiny();
  o.iterations = 1000;
  o.minIterations = 40;
  o.warmMinIterations = 20;
  o.placements = 2;
  fs::create_directories(dir + "/case");
  OpenFoamDragEvaluator ev(o);
  EXPECT_EQ(ev.name().substr(ev.name().size() - 20), ":placements=2:avg=20");
  const Evaluation e = ev.evaluate(stl, dir + "/case", 0);
  ASSERT_TRUE(e.ok()) << e.reason;
  const double c0 = e.diagnostics.at("cd_placement_0"), c1 = e.diagnostics.at("cd_placement_1");
  EXPECT_NEAR(e.objectives.at("cd"), (c0 + c1) / 2, 1e-12);
  EXPECT_NEAR(e.diagnostics.at("cd_placement_spread"), std::fabs(c0 - c1) / ((c0 + c1) / 2), 1e-12);
  EXPECT_EQ(e.diagnostics.at("placements"), 2);
  EXPECT_EQ(e.diagnostics.at("warm_start"), 0);  // placement 0 had no hint
  const std::string p1 = dir + "/case/placements/1";
  ASSERT_TRUE(fs::exists(p1 + "/log.mapFields"));
  const Evaluation e1 = evaluationFromJson(test::slurp(p1 + "/evaluation.json"), p1);
  ASSERT_TRUE(e1.ok()) << e1.reason;
  EXPECT_EQ(e1.objectives.at("cd"), c1);
  EXPECT_EQ(e1.diagnostics.at("warm_start"), 1);
  EXPECT_EQ(e1.startedFrom.rfind(fs::absolute(dir + "/case").string() + "/", 0), 0u) << e1.startedFrom;
  const Evaluation e0 = evaluationFromJson(test::slurp(dir + "/case/evaluation.json"), dir);
  EXPECT_EQ(e0.objectives.at("cd"), e.objectives.at("cd"));  // the case folder holds the combined result
  // The iterations are the cost: both placements' (placement 0 cold, so at least its floor).
  EXPECT_GE(e.diagnostics.at("iterations"), o.minIterations + e1.diagnostics.at("iterations"));
  // A quarter and three quarters of a surface cell (L / (2 * 2^2)) towards -x, -y, -z.
  const double cell = readMesh(stl).bounds().maxExtent() / 2 / 4;
  for (const auto& [folder, d] : {std::pair{dir + "/case", 0.25 * cell}, std::pair{p1, 0.75 * cell}}) {
    const auto offset = nlohmann::json::parse(test::slurp(folder + "/levelmorph_case.json"))["mesh_offset"];
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(offset[a].get<double>(), -d, 1e-12) << folder << " " << a;
  }

  // Placement 1 on its own, cold: the same Cd within the tolerance.
  OpenFoamOptions cold = o;
  cold.placements = 1;
  cold.meshOffset = {-0.75 * cell, -0.75 * cell, -0.75 * cell};
  fs::create_directories(dir + "/cold1");
  const Evaluation c = runDragCase(stl, dir + "/cold1", cold);
  ASSERT_TRUE(c.ok()) << c.reason;
  EXPECT_EQ(c.diagnostics.at("warm_start"), 0);
  EXPECT_LE(e1.diagnostics.at("iterations"), c.diagnostics.at("iterations"));
  EXPECT_NEAR(c1, c.objectives.at("cd"), o.cdTolerance * c.objectives.at("cd"));

  // One placement in the same folder: the other placements' cases are gone, not left beside a new result.
  OpenFoamOptions single = o;
  single.placements = 1;
  const Evaluation one = OpenFoamDragEvaluator(single).evaluate(stl, dir + "/case", 0);
  ASSERT_TRUE(one.ok()) << one.reason;
  EXPECT_FALSE(fs::exists(dir + "/case/placements"));
  EXPECT_EQ(one.diagnostics.count("placements"), 0u);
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
  o.stopWhenConverged = false;  // else a quiet machine converges (about 370 iterations) inside the 4 s
  o.timeoutSeconds = 4;
  const Evaluation e = runDragCase(stl, dir + "/case", o);
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("timeout"), std::string::npos) << e.reason;
  EXPECT_LT(e.seconds, 20);
}

}  // namespace
}  // namespace lm
