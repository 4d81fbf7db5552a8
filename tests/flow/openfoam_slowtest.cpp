// OpenFOAM accuracy and failure cases (label "slow"): each meshes an STL that levelmorph produced, as the
// real pipeline does. Reference values: /work/shared/reference/validation.md (docs/FLOW.md has the table).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "flow_test_util.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/openfoam.h"
#include "levelmorph/rasterise.h"
#include "levelmorph/solid.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

void requireFoam() {
  try {
    requireOpenFoam(OpenFoamOptions{});
  } catch (const std::exception& e) {
    FAIL() << e.what() << " -- the flow tests need OpenFOAM: run scripts/setup";
  }
}

Evaluation run(const std::string& tag, const std::string& spec, const OpenFoamOptions& o) {
  const std::string dir = test::tempDir(tag);
  const std::string stl = test::levelmorphStl(spec, 64, dir + "/shape.stl");
  fs::create_directories(dir + "/case");
  Evaluation e = runDragCase(stl, dir + "/case", o);
  auto d = [&](const char* k) { return e.diagnostics.count(k) ? e.diagnostics.at(k) : NAN; };
  std::printf("[%s] %s: %s cd=%.4f cells=%.0f iterations=%.0f layers=%.0f%% time=%.1fs (mesh %.1fs) %s %s\n",
              tag.c_str(), spec.c_str(), e.ok() ? "done" : "FAILED", e.ok() ? e.objectives.at("cd") : NAN, d("cells"),
              d("iterations"), 100 * d("layer_coverage"), e.seconds, d("seconds_mesh"), e.reason.c_str(),
              e.note.c_str());
  return e;
}

OpenFoamOptions tiny() { return test::tinyCase(600); }

// Schiller-Naumann at Re = 100: 24/Re (1 + 0.15 Re^0.687) = 1.09. The default mesh (D/16 at the surface,
// ~17k cells) with 2.2 % blockage reads about 3 % high.
TEST(OpenFoamAccuracy, LaminarSphereRe100) {
  requireFoam();
  OpenFoamOptions o;
  o.laminar = true;
  o.re = 100;
  o.iterations = 300;
  const Evaluation e = run("of_lam100", "sphere:r=0.5", o);
  ASSERT_TRUE(e.ok()) << e.reason;
  const double sn = 24.0 / 100 * (1 + 0.15 * std::pow(100.0, 0.687));
  EXPECT_NEAR(e.objectives.at("cd"), sn, 0.05 * sn);
}

// RANS k-omega SST at Re = 1e4: the reference band 0.39-0.47 (Clift 0.41 at 1e4, Morrison 0.40).
TEST(OpenFoamAccuracy, RansSphereRe1e4) {
  requireFoam();
  OpenFoamOptions o;
  o.re = 1e4;
  const Evaluation e = run("of_rans1e4", "sphere:r=0.5", o);
  ASSERT_TRUE(e.ok()) << e.reason;
  EXPECT_GE(e.objectives.at("cd"), 0.39);
  EXPECT_LE(e.objectives.at("cd"), 0.47);
}

// Cube face-on at Re = 1e4: 1.05-1.07 in free air. Separation is fixed at the sharp front edges, so RANS
// gets it roughly right; the coarse mesh (L/16), the 2.8 % blockage of the default domain (which raises a
// bluff body's Cd by several per cent) and the rounded edges of a res-64 STL make 10 % the tolerance we
// can justify: measured 1.13 on 22k cells.
TEST(OpenFoamAccuracy, CubeFaceOnRe1e4) {
  requireFoam();
  OpenFoamOptions o;
  o.re = 1e4;
  const Evaluation e = run("of_cube", "box:size=1", o);
  ASSERT_TRUE(e.ok()) << e.reason;
  EXPECT_NEAR(e.objectives.at("cd"), 1.06, 0.106);
}

// Full relaxation of p and U on a coarse RANS case blows up: OpenFOAM's FPE trap ends it with signal 8.
TEST(OpenFoamFailures, DivergenceIsAFailedEvaluation) {
  requireFoam();
  OpenFoamOptions o = tiny();
  o.laminar = false;
  o.re = 1e6;
  o.simplec = false;  // SIMPLE, p and U unrelaxed
  o.relaxP = 1.0;
  o.relaxU = 1.0;
  o.relaxTurbulence = 1.0;
  o.iterations = 300;
  const Evaluation e = run("of_diverge", "sphere:r=0.5", o);
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("diverged"), std::string::npos) << e.reason;
  EXPECT_TRUE(fs::exists(e.workDir + "/log.simpleFoam"));
}

TEST(OpenFoamFailures, MeshOfTheWrongRegion) {
  requireFoam();
  OpenFoamOptions o;
  o.locationInMesh = Vec3{0.0123, 0.0234, 0.0345};
  const Evaluation e = run("of_wrongregion", "sphere:r=0.5", o);
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("wrong region"), std::string::npos) << e.reason;
}

// Issue 15, deliverable 3: the axial cylinder moved by half a default surface cell (L/32) along the flow,
// re-rasterised on the lattice the unmoved one has in a workflow (the triad's voxel, 0.01, its samples half a
// voxel off the centre, as SdfGrid::covering puts them) and meshed on the same background cells (the inlet
// kept where it was), against the unmoved one. The goals: Cd within 2 % and layer coverage above 90 %
// on both. bench/drag_repeatability.py runs all shapes and offsets; docs/FLOW.md, "Repeatability", has the
// table: this offset puts the flat front through the surface cells' centres, the cylinder's worst.
TEST(OpenFoamRepeatability, AxialCylinderMovedHalfASurfaceCell) {
  requireFoam();
  const std::string dir = test::tempDir("of_repeat");
  const double h = 0.01, dx = 1.0 / 32;
  const Solid cylinder = parseSolidSpec("cylinder:r=0.5,h=1,rot=0,90,0");
  LatticeOptions lo;
  lo.voxel = h;
  lo.anchor = makeLattice(cylinder.bounds(), lo).origin();  // the unmoved shape's lattice, kept in the world
  auto stl = [&](double move, const std::string& name) {
    const Solid s = cylinder.translated({move, 0, 0});
    const std::string path = dir + "/" + name + ".stl";
    writeStl(path, extractSurface(rasterise(s, lo)));
    return path;
  };
  const std::string a = stl(0, "at0"), b = stl(dx, "moved");
  const BBox ba = readMesh(a).bounds(), bb = readMesh(b).bounds();
  OpenFoamOptions o;
  o.re = 1e4;
  const double inlet = ba.lo.x - o.domain.upstream * ba.maxExtent();
  fs::create_directories(dir + "/case_at0");
  fs::create_directories(dir + "/case_moved");
  const Evaluation e0 = runDragCase(a, dir + "/case_at0", o);
  o.domain.upstream = (bb.lo.x - inlet) / bb.maxExtent();
  const Evaluation e1 = runDragCase(b, dir + "/case_moved", o);
  ASSERT_TRUE(e0.ok()) << e0.reason;
  ASSERT_TRUE(e1.ok()) << e1.reason;
  const double c0 = e0.objectives.at("cd"), c1 = e1.objectives.at("cd");
  std::printf("[of_repeat] cd %.4f / %.4f (%.2f %%), coverage %.3f / %.3f\n", c0, c1, 100 * std::fabs(c1 - c0) / c0,
              e0.diagnostics.at("layer_coverage"), e1.diagnostics.at("layer_coverage"));
  EXPECT_GT(e0.diagnostics.at("layer_coverage"), 0.9);
  EXPECT_GT(e1.diagnostics.at("layer_coverage"), 0.9);
  EXPECT_NEAR(c1, c0, 0.02 * 0.5 * (c0 + c1));
}

// decomposePar (hierarchical) + mpirun -np 2 + reconstructPar gives the serial answer.
TEST(OpenFoamParallel, TwoRanksMatchSerial) {
  requireFoam();
  OpenFoamOptions o = tiny();
  const Evaluation serial = run("of_np1", "sphere:r=0.5", o);
  o.np = 2;
  const Evaluation par = run("of_np2", "sphere:r=0.5", o);
  ASSERT_TRUE(serial.ok()) << serial.reason;
  ASSERT_TRUE(par.ok()) << par.reason;
  EXPECT_NEAR(par.objectives.at("cd"), serial.objectives.at("cd"), 0.02 * serial.objectives.at("cd"));
  EXPECT_TRUE(fs::exists(par.workDir + "/processor1"));
  EXPECT_TRUE(fs::exists(par.workDir + "/60/U"));  // reconstructed
}

// Issue 15, RANS: a warm start (the cylinder's converged fields mapped onto the cube's coarse mesh) gives
// the cube's cold Cd within the convergence tolerance (cdTolerance, 2 % of Cd: a converged Cd is only
// defined to within the spread the window criterion allows), in fewer iterations. Both stop on convergence.
TEST(OpenFoamWarmStart, RansCubeFromCylinderMatchesCold) {
  requireFoam();
  OpenFoamOptions o;
  o.re = 1e4;
  applyMeshPreset(o, "coarse");
  const Evaluation a = run("of_warm_cyl", "cylinder:r=0.5,h=1,rot=0,90,0", o);
  const Evaluation cold = run("of_warm_cube_cold", "box:size=1", o);
  ASSERT_TRUE(a.ok()) << a.reason;
  ASSERT_TRUE(cold.ok()) << cold.reason;
  const std::string dir = test::tempDir("of_warm_cube");
  const std::string stl = test::levelmorphStl("box:size=1", 64, dir + "/shape.stl");
  fs::create_directories(dir + "/case");
  const Evaluation warm = OpenFoamDragEvaluator(o).evaluateFrom(stl, dir + "/case", 0, StartHint{a.workDir});
  ASSERT_TRUE(warm.ok()) << warm.reason;
  std::printf("cube cold: cd=%.5f iterations=%.0f; warm from the cylinder: cd=%.5f iterations=%.0f (%s)\n",
              cold.objectives.at("cd"), cold.diagnostics.at("iterations"), warm.objectives.at("cd"),
              warm.diagnostics.at("iterations"), warm.startedFrom.c_str());
  EXPECT_EQ(warm.diagnostics.at("warm_start"), 1);
  EXPECT_FALSE(warm.startedFrom.empty());
  EXPECT_EQ(warm.diagnostics.at("converged"), 1);
  EXPECT_LT(warm.diagnostics.at("iterations"), cold.diagnostics.at("iterations"));
  EXPECT_NEAR(warm.objectives.at("cd"), cold.objectives.at("cd"), o.cdTolerance * cold.objectives.at("cd"));
}

// The paper's domain sizing: walls too close to the body see the wake, and are moved out.
TEST(OpenFoamDomain, SizingWidensUntilTheWallsAreClear) {
  requireFoam();
  const std::string dir = test::tempDir("of_sizing");
  const std::string stl = test::levelmorphStl("sphere:r=0.5", 48, dir + "/shape.stl");
  OpenFoamOptions o = tiny();
  o.domain.lateral = 0.5;
  const DomainSizing s = sizeDomain({stl}, dir, o, 0.05, 2.0, 3);
  std::printf("sizing: lateral %.3g after %d rounds, deficit %.4f, %s\n", s.domain.lateral, s.rounds,
              s.deficits.empty() ? -1.0 : s.deficits.back(), s.note.c_str());
  EXPECT_GT(s.domain.lateral, 0.5);
  EXPECT_GE(s.rounds, 2);
  ASSERT_FALSE(s.deficits.empty());
  EXPECT_TRUE(s.ok) << s.note;
}

}  // namespace
}  // namespace lm
