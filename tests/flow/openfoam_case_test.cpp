// OpenFOAM case generation: the plan from the body, and every file read back.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>

#include "flow_test_util.h"
#include "levelmorph/error.h"
#include "levelmorph/openfoam.h"

namespace lm {
namespace {

using test::readFoamFile;

TEST(FrontalArea, SphereAndBoxMatchTheirShadows) {
  const TriMesh s = test::uvSphere(0.5, {0, 0, 0}, 20000);
  EXPECT_NEAR(frontalArea(s), std::numbers::pi * 0.25, 0.01 * std::numbers::pi * 0.25);
  const TriMesh b = test::boxMesh({0, -0.2, -0.3}, {2, 0.2, 0.3});  // shadow 0.4 x 0.6, whatever its length
  EXPECT_NEAR(frontalArea(b), 0.24, 0.24 * 0.01);
}

TEST(FrontalArea, ConcaveShadowIsTheUnionNotTheSum) {
  // Two boxes one behind the other along x: the shadow is counted once.
  TriMesh m = test::boxMesh({0, 0, 0}, {1, 1, 1});
  m.append(test::boxMesh({2, 0.5, 0}, {3, 1.5, 1}));
  EXPECT_NEAR(frontalArea(m), 1.5, 0.015);
}

TEST(PlanCase, DomainFromBodyMultiples) {
  const TriMesh b = test::boxMesh({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  OpenFoamOptions o;
  o.re = 1e4;
  const CasePlan p = planCase(b, o);
  EXPECT_DOUBLE_EQ(p.bodySize, 1.0);
  EXPECT_NEAR(p.refArea, 1.0, 0.01);
  EXPECT_DOUBLE_EQ(p.refLength, 1.0);
  EXPECT_DOUBLE_EQ(p.nu, 1e-4);
  EXPECT_NEAR(p.domain.lo.x, -0.5 - 3.5, 1e-12);
  EXPECT_GE(p.domain.hi.x, 0.5 + 7.5 - 1e-12);
  EXPECT_NEAR(p.domain.lo.y, -3.0, 1e-12);
  EXPECT_NEAR(p.domain.hi.z, 3.0, 1e-12);
  EXPECT_EQ(p.cells[0], 24);
  EXPECT_EQ(p.cells[1], 12);
  EXPECT_EQ(p.cells[2], 12);
  EXPECT_NEAR(p.blockage, 1.0 / 36, 1e-3);
  // The kept point is in the fluid, upstream of the body.
  EXPECT_LT(p.locationInMesh.x, b.bounds().lo.x);
  EXPECT_TRUE(p.domain.contains(p.locationInMesh));
  // Wider walls on request.
  o.domain.lateral = 5;
  EXPECT_NEAR(planCase(b, o).domain.hi.y, 5.5, 1e-12);
  // Explicit references win.
  o.refArea = 2;
  o.refLength = 3;
  const CasePlan q = planCase(b, o);
  EXPECT_DOUBLE_EQ(q.refArea, 2);
  EXPECT_DOUBLE_EQ(q.nu, 3e-4);
}

// One placement of the flow mesh (runPlacedDragCase): every cell face and the kept point move by the
// offset, the body does not, and the gaps to the walls stay whole cells from the inlet (x) and centred
// cells moved (y, z). Exact up to rounding: the offsets are sums of a few doubles.
TEST(PlanCase, MeshOffsetMovesTheCellsNotTheBody) {
  const TriMesh b = test::boxMesh({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  OpenFoamOptions o;
  const CasePlan p = planCase(b, o);
  o.meshOffset = {-0.03, 0.02, -0.01};
  const CasePlan q = planCase(b, o);
  EXPECT_NEAR(q.domain.lo.x, p.domain.lo.x - 0.03, 1e-12);
  EXPECT_NEAR(q.domain.lo.y, p.domain.lo.y + 0.02, 1e-12);
  EXPECT_NEAR(q.domain.hi.y, p.domain.hi.y + 0.02, 1e-12);
  EXPECT_NEAR(q.domain.lo.z, p.domain.lo.z - 0.01, 1e-12);
  EXPECT_NEAR(q.domain.hi.z, p.domain.hi.z - 0.01, 1e-12);
  EXPECT_EQ(q.cells[1], p.cells[1]);
  EXPECT_EQ(q.cells[2], p.cells[2]);
  // x: the outlet stays at least `downstream` behind the body; the cells are still whole.
  EXPECT_GE(q.domain.hi.x, 0.5 + 7.5 - 1e-12);
  EXPECT_NEAR((q.domain.hi.x - q.domain.lo.x) / q.backgroundCell, q.cells[0], 1e-9);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(q.locationInMesh[a] - p.locationInMesh[a], o.meshOffset[a], 1e-12) << a;
  EXPECT_EQ(q.body.lo.x, p.body.lo.x);
  EXPECT_DOUBLE_EQ(q.frontalArea, p.frontalArea);
}

// No placement puts a front that planCase put on a cell face through the cells' centres (half a cell on),
// where the axial cylinder reads 3-5 % low; odd K keeps the plain case as placement 0. Exact: small
// fractions of doubles.
TEST(PlacementPhase, EvenlySpacedAndNeverHalfACell) {
  EXPECT_EQ(placementPhase(0, 1), 0);
  EXPECT_EQ(placementPhase(0, 3), 0);
  EXPECT_DOUBLE_EQ(placementPhase(1, 3), 1.0 / 3);
  EXPECT_DOUBLE_EQ(placementPhase(2, 3), 2.0 / 3);
  EXPECT_EQ(placementPhase(0, 2), 0.25);
  EXPECT_EQ(placementPhase(1, 2), 0.75);
  EXPECT_EQ(placementPhase(3, 4), 0.875);
  for (int k = 1; k <= 64; ++k)
    for (int j = 0; j < k; ++j) {
      EXPECT_NE(placementPhase(j, k), 0.5) << j << "/" << k;
      EXPECT_GE(placementPhase(j, k), 0);
      EXPECT_LT(placementPhase(j, k), 1);
      if (j > 0) {
        EXPECT_NEAR(placementPhase(j, k) - placementPhase(j - 1, k), 1.0 / k, 1e-15);
      }
    }
}

TEST(PlanCase, BadInputsAreErrors) {
  OpenFoamOptions o;
  EXPECT_THROW(planCase(TriMesh{}, o), Error);
  o.backgroundCells = 1;  // snappyHexMesh would miss the body
  EXPECT_THROW(planCase(test::boxMesh({0, 0, 0}, {1, 1, 1}), o), Error);
  o.backgroundCells = 2;
  o.re = -1;
  EXPECT_THROW(planCase(test::boxMesh({0, 0, 0}, {1, 1, 1}), o), Error);
}

// The evaluator's name is a run store's identity: the mesh, with its layer check when relaxed (that changed
// the meshes' layers; the strict check keeps the names of before); the averaging window and the
// criterion (they define the number) when not the defaults; not the floors, stopping and warm starts (they
// move a converged result only within the tolerance), so a run resumes with other floors.
TEST(DragEvaluatorName, NamesOnlyNonDefaultSettingsThatDefineTheNumber) {
  const std::string base =
      "openfoam:drag:re=10000:kOmegaSST:mesh=2/3/2/3:domain=3.5/7.5/2.5:it=400:layer_check=relaxed:simplec";
  EXPECT_EQ(OpenFoamDragEvaluator().name(), base);
  OpenFoamOptions coarse;
  applyMeshPreset(coarse, "coarse");
  EXPECT_EQ(OpenFoamDragEvaluator(coarse).name(),
            "openfoam:drag:re=10000:kOmegaSST:mesh=2/2/1/2:domain=3.5/7.5/2.5:it=400:layer_check=relaxed:simplec");
  coarse.relaxedLayerQuality = false;  // the demo's stores before 2026-12-25
  EXPECT_EQ(OpenFoamDragEvaluator(coarse).name(),
            "openfoam:drag:re=10000:kOmegaSST:mesh=2/2/1/2:domain=3.5/7.5/2.5:it=400:simplec");
  coarse.simplec = false;  // and before SIMPLEC
  EXPECT_EQ(OpenFoamDragEvaluator(coarse).name(),
            "openfoam:drag:re=10000:kOmegaSST:mesh=2/2/1/2:domain=3.5/7.5/2.5:it=400");
  OpenFoamOptions o;
  o.minIterations = 200;
  o.warmMinIterations = 90;
  o.stopWhenConverged = false;
  o.warmStart = false;
  EXPECT_EQ(OpenFoamDragEvaluator(o).name(), base);
  o.averageWindow = 50;
  EXPECT_EQ(OpenFoamDragEvaluator(o).name(), base + ":avg=50");
  o.cdTolerance = 0.01;
  EXPECT_EQ(OpenFoamDragEvaluator(o).name(), base + ":avg=50:tol=0.01");
  o.placements = 4;  // the mean over four placements of the flow mesh is another number
  EXPECT_EQ(OpenFoamDragEvaluator(o).name(), base + ":placements=4:avg=50:tol=0.01");
  o.featureAngle = 120;  // another set of snapped edges: another mesh
  EXPECT_EQ(OpenFoamDragEvaluator(o).name(), base + ":placements=4:feature_angle=120:avg=50:tol=0.01");
  EXPECT_EQ(OpenFoamOptions().warmMinIterations, 100);  // the floor study (docs/FLOW.md): the window
}

TEST(MeshPreset, CoarseAndDefaultSetOnlyTheMesh) {
  OpenFoamOptions o;
  o.re = 123;
  o.iterations = 300;
  applyMeshPreset(o, "coarse");
  EXPECT_EQ(o.surfaceLevel, 2);
  EXPECT_EQ(o.wakeLevel, 1);
  EXPECT_EQ(o.layers, 2);
  EXPECT_DOUBLE_EQ(o.backgroundCells, 2);
  EXPECT_DOUBLE_EQ(o.re, 123);  // physics and solver untouched
  EXPECT_EQ(o.iterations, 300);
  const std::string coarse = OpenFoamDragEvaluator(o).name();
  applyMeshPreset(o, "default");
  const OpenFoamOptions d;
  EXPECT_EQ(o.surfaceLevel, d.surfaceLevel);
  EXPECT_EQ(o.wakeLevel, d.wakeLevel);
  EXPECT_EQ(o.layers, d.layers);
  // The evaluator's name carries the mesh, so a run store refuses to mix the two.
  EXPECT_NE(OpenFoamDragEvaluator(o).name(), coarse);
  EXPECT_NE(coarse.find("mesh=2/2/1/2"), std::string::npos) << coarse;
  EXPECT_THROW(applyMeshPreset(o, "fine-ish"), Error);
  // The coarse surface level is written into snappyHexMeshDict.
  applyMeshPreset(o, "coarse");
  const TriMesh b = test::boxMesh({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  const std::string dir = test::tempDir("of_mesh_preset");
  writeCase(dir, b, o, planCase(b, o));
  const std::string snappy = test::slurp(dir + "/system/snappyHexMeshDict");
  EXPECT_NE(snappy.find("level (2 2)"), std::string::npos);
  EXPECT_NE(snappy.find("nSurfaceLayers 2;"), std::string::npos);
  // Every preset takes the relaxed layer check since 2026-12-25 (OpenFoamOptions::relaxedLayerQuality:
  // measured); a preset sets it over a hand-set strict one, as it sets every mesh field.
  EXPECT_TRUE(o.relaxedLayerQuality);
  EXPECT_NE(snappy.find("nRelaxedIter 0;"), std::string::npos);
  o.relaxedLayerQuality = false;
  applyMeshPreset(o, "default");
  EXPECT_TRUE(o.relaxedLayerQuality);
}

// The GA's default tie tolerance is the repeatability measured on the mesh the evaluator meshes on
// (docs/FLOW.md, "Repeatability"): each preset gets its own, and a hand-set level the nearest preset's.
TEST(MeshPreset, RepeatabilityIsTheMeshsOwn) {
  OpenFoamOptions o;
  const double coarse = OpenFoamDragEvaluator::kDragRepeatabilityCoarseRelaxed;
  const double byDefault = OpenFoamDragEvaluator::kDragRepeatability;
  const double fine = OpenFoamDragEvaluator::kDragRepeatabilityFine;
  const auto tol = [](const OpenFoamOptions& x) { return OpenFoamDragEvaluator(x).repeatability("cd"); };
  EXPECT_EQ(tol(o), byDefault);
  applyMeshPreset(o, "coarse");
  EXPECT_EQ(tol(o), coarse);
  o.relaxedLayerQuality = false;  // the strict check's layers came and went with a sub-cell move
  EXPECT_EQ(tol(o), OpenFoamDragEvaluator::kDragRepeatabilityCoarse);
  EXPECT_GT(OpenFoamDragEvaluator::kDragRepeatabilityCoarse, coarse);
  applyMeshPreset(o, "fine");
  EXPECT_EQ(tol(o), fine);
  applyMeshPreset(o, "default");
  o.simplec = false;
  EXPECT_EQ(tol(o), OpenFoamDragEvaluator::kDragRepeatabilitySimple);
  EXPECT_EQ(OpenFoamDragEvaluator(o).repeatability("cl"), 0);
  // Three placements of the flow mesh, measured on the default mesh with SIMPLEC only; any other count, mesh
  // or coupling keeps the one placement's figure.
  o.simplec = true;
  o.placements = 3;
  EXPECT_EQ(tol(o), OpenFoamDragEvaluator::kDragRepeatabilityPlaced3);
  EXPECT_LT(OpenFoamDragEvaluator::kDragRepeatabilityPlaced3, byDefault);
  o.placements = 4;
  EXPECT_EQ(tol(o), byDefault);
  o.placements = 3;
  applyMeshPreset(o, "coarse");
  EXPECT_EQ(tol(o), coarse);
  // The coarsest mesh spreads most.
  EXPECT_GT(coarse, fine);
  EXPECT_GT(coarse, byDefault);
}

TEST(WriteCase, EveryFileReadsBackWithTheRightContent) {
  const std::string dir = test::tempDir("flow_case") + "/case";
  const TriMesh body = test::uvSphere(0.5, {0, 0, 0}, 4000);
  OpenFoamOptions o;
  o.re = 2e4;
  o.np = 2;
  o.iterations = 321;
  const CasePlan p = planCase(body, o);
  writeCase(dir, body, o, p);

  EXPECT_EQ(readMesh(dir + "/constant/triSurface/body.stl").triangleCount(), body.triangleCount());
  const auto bm = readFoamFile(dir + "/system/blockMeshDict");
  EXPECT_NE(test::at(bm, "blocks").find("(24 12 12)"), std::string::npos) << test::at(bm, "blocks");
  // boundary is a list of patch dictionaries: read its inside as a dictionary.
  const std::string blist = test::at(bm, "boundary");
  const auto bd = test::readFoamDict(blist.substr(blist.find('(') + 1, blist.rfind(')') - blist.find('(') - 1));
  for (const char* patch : {"inlet", "outlet", "sides"}) EXPECT_EQ(test::at(bd, std::string(patch) + "/type"), "patch");
  EXPECT_EQ(test::at(bd, "inlet/faces"), "((0 4 7 3))");
  EXPECT_NE(test::at(bd, "sides/faces").find("(4 5 6 7)"), std::string::npos);

  const auto sh = readFoamFile(dir + "/system/snappyHexMeshDict");
  EXPECT_EQ(test::at(sh, "addLayers"), "true");
  EXPECT_EQ(test::at(sh, "geometry/body.stl/type"), "triSurfaceMesh");
  EXPECT_EQ(test::at(sh, "geometry/body.stl/name"), "body");
  EXPECT_EQ(test::at(sh, "castellatedMeshControls/refinementSurfaces/body/level"), "(3 3)");
  EXPECT_EQ(test::at(sh, "castellatedMeshControls/refinementSurfaces/body/patchInfo/type"), "wall");
  EXPECT_EQ(test::at(sh, "castellatedMeshControls/refinementRegions/wake/levels"), "((1e15 2))");
  EXPECT_EQ(test::at(sh, "addLayersControls/layers/\"body.*\"/nSurfaceLayers"), "3");
  EXPECT_EQ(test::at(sh, "meshQualityControls/maxNonOrtho"), "65");  // inline, not #includeEtc
  // Layers use the relaxed quality from their first iteration, and only the layers relax the tet test:
  // snapping keeps 1e-15 (docs/FLOW.md, "Repeatability": coverage 78 % -> 100 % on the demo's best shape).
  EXPECT_EQ(test::at(sh, "addLayersControls/nRelaxedIter"), "0");
  EXPECT_EQ(test::at(sh, "meshQualityControls/relaxed/minTetQuality"), "-1e30");
  EXPECT_EQ(test::at(sh, "meshQualityControls/relaxed/maxNonOrtho"), "75");
  EXPECT_EQ(test::at(sh, "meshQualityControls/minTetQuality"), "1e-15");
  EXPECT_EQ(sh.count("#includeEtc"), 0u);
  std::istringstream loc(test::at(sh, "castellatedMeshControls/locationInMesh").substr(1));
  Vec3 l;
  loc >> l.x >> l.y >> l.z;
  EXPECT_NEAR(l.x, p.locationInMesh.x, 1e-9);

  const auto cd = readFoamFile(dir + "/system/controlDict");
  EXPECT_EQ(test::at(cd, "application"), "simpleFoam");
  EXPECT_EQ(test::at(cd, "endTime"), "321");
  EXPECT_EQ(test::at(cd, "startFrom"), "latestTime");
  EXPECT_EQ(test::at(cd, "functions/forceCoeffs/type"), "forceCoeffs");
  EXPECT_EQ(test::at(cd, "functions/forceCoeffs/patches"), "(\"body.*\")");
  EXPECT_EQ(test::at(cd, "functions/forceCoeffs/dragDir"), "(1 0 0)");
  EXPECT_NEAR(std::stod(test::at(cd, "functions/forceCoeffs/Aref")), p.refArea, 1e-9);
  EXPECT_NEAR(std::stod(test::at(cd, "functions/forceCoeffs/lRef")), p.refLength, 1e-9);
  EXPECT_EQ(test::at(cd, "functions/wallSamples/type"), "sets");

  const auto dp = readFoamFile(dir + "/system/decomposeParDict");
  EXPECT_EQ(test::at(dp, "numberOfSubdomains"), "2");
  EXPECT_EQ(test::at(dp, "method"), "hierarchical");  // scotch is a stub in Debian's build

  const auto tr = readFoamFile(dir + "/constant/transportProperties");
  EXPECT_NEAR(std::stod(test::at(tr, "nu")), p.refLength / 2e4, 1e-12);
  EXPECT_EQ(test::at(readFoamFile(dir + "/constant/turbulenceProperties"), "RAS/RASModel"), "kOmegaSST");

  const auto fs = readFoamFile(dir + "/system/fvSchemes");
  EXPECT_EQ(test::at(fs, "ddtSchemes/default"), "steadyState");
  EXPECT_EQ(fs.count("divSchemes/div(phi,omega)"), 1u);
  const auto fv = readFoamFile(dir + "/system/fvSolution");
  EXPECT_EQ(test::at(fv, "solvers/p/solver"), "GAMG");
  EXPECT_EQ(test::at(fv, "relaxationFactors/fields/p"), "1");  // SIMPLEC (the test below)

  // Boundary conditions: every field names all four patches.
  const auto U = readFoamFile(dir + "/0.orig/U");
  EXPECT_EQ(test::at(U, "boundaryField/inlet/type"), "fixedValue");
  EXPECT_EQ(test::at(U, "boundaryField/inlet/value"), "uniform (1 0 0)");
  EXPECT_EQ(test::at(U, "boundaryField/outlet/type"), "inletOutlet");
  EXPECT_EQ(test::at(U, "boundaryField/sides/type"), "slip");
  EXPECT_EQ(test::at(U, "boundaryField/\"body.*\"/type"), "noSlip");
  EXPECT_EQ(test::at(readFoamFile(dir + "/0.orig/p"), "boundaryField/outlet/type"), "fixedValue");
  EXPECT_EQ(test::at(readFoamFile(dir + "/0.orig/k"), "boundaryField/\"body.*\"/type"), "kqRWallFunction");
  EXPECT_EQ(test::at(readFoamFile(dir + "/0.orig/omega"), "boundaryField/\"body.*\"/type"), "omegaWallFunction");
  EXPECT_EQ(test::at(readFoamFile(dir + "/0.orig/nut"), "boundaryField/\"body.*\"/type"), "nutUSpaldingWallFunction");

  // Allrun: executable, Debian's environment, root-safe mpirun.
  struct stat st {};
  ASSERT_EQ(::stat((dir + "/Allrun").c_str(), &st), 0);
  EXPECT_TRUE(st.st_mode & S_IXUSR);
  const std::string allrun = test::slurp(dir + "/Allrun");
  for (const char* s : {"WM_PROJECT_DIR", "--allow-run-as-root", "snappyHexMesh -overwrite", "decomposePar",
                        "reconstructPar", "simpleFoam -parallel", "0.orig"})
    EXPECT_NE(allrun.find(s), std::string::npos) << s;
  EXPECT_EQ(allrun.find("bashrc"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir + "/levelmorph_case.json"));
}

// SIMPLEC by default: p unrelaxed, U, k and omega at their factors; SIMPLE relaxes p by relaxP. Named.
TEST(WriteCase, SimplecOrSimpleAsChosenAndNamed) {
  const std::string dir = test::tempDir("flow_case_simplec") + "/case";
  const TriMesh body = test::boxMesh({0, 0, 0}, {1, 1, 1});
  OpenFoamOptions o;
  ASSERT_TRUE(o.simplec);
  writeCase(dir, body, o, planCase(body, o));
  const auto c = readFoamFile(dir + "/system/fvSolution");
  EXPECT_EQ(test::at(c, "SIMPLE/consistent"), "yes");
  EXPECT_EQ(test::at(c, "relaxationFactors/fields/p"), "1");
  EXPECT_EQ(test::at(c, "relaxationFactors/equations/U"), "0.7");
  EXPECT_EQ(test::at(c, "relaxationFactors/equations/\"(k|omega)\""), "0.7");
  // The case says which coupling it was written for (a rerun or a reader of the folder needs it).
  EXPECT_NE(test::slurp(dir + "/levelmorph_case.json").find("\"simplec\": true"), std::string::npos);
  const std::string simplecName = OpenFoamDragEvaluator(o).name();

  o.simplec = false;
  o.relaxP = 0.25;
  writeCase(dir, body, o, planCase(body, o));
  const auto s = readFoamFile(dir + "/system/fvSolution");
  EXPECT_EQ(test::at(s, "SIMPLE/consistent"), "no");
  EXPECT_EQ(test::at(s, "relaxationFactors/fields/p"), "0.25");
  EXPECT_NE(test::slurp(dir + "/levelmorph_case.json").find("\"simplec\": false"), std::string::npos);
  EXPECT_EQ(simplecName, OpenFoamDragEvaluator(o).name() + ":simplec");
}

// Allclean removes what a run writes (the same folders a rerun in place removes first, foam_files.cpp) and
// keeps what the case was written with.
TEST(WriteCase, AllcleanRemovesTheRunAndKeepsTheSetUp) {
  namespace fs = std::filesystem;
  const std::string dir = test::tempDir("flow_case_allclean") + "/case";
  const TriMesh body = test::boxMesh({0, 0, 0}, {1, 1, 1});
  OpenFoamOptions o;
  writeCase(dir, body, o, planCase(body, o));
  for (const char* d : {"constant/polyMesh", "constant/extendedFeatureEdgeMesh", "postProcessing/forceCoeffs/0", "0",
                        "300", "processor0/300"})
    fs::create_directories(dir + "/" + d);
  for (const char* f : {"log.simpleFoam", "constant/triSurface/body.eMesh", "constant/polyMesh/points"})
    std::ofstream(dir + "/" + f) << "x\n";
  ASSERT_EQ(std::system(("sh " + dir + "/Allclean").c_str()), 0);
  for (const char* gone : {"constant/polyMesh", "constant/extendedFeatureEdgeMesh", "postProcessing", "0", "300",
                           "processor0", "log.simpleFoam", "constant/triSurface/body.eMesh"})
    EXPECT_FALSE(fs::exists(dir + "/" + gone)) << gone;
  for (const char* kept :
       {"system/controlDict", "0.orig/U", "constant/triSurface/body.stl", "levelmorph_case.json", "Allrun", "Allclean"})
    EXPECT_TRUE(fs::exists(dir + "/" + kept)) << kept;
}

TEST(WriteCase, LaminarSwitchesTheModel) {
  const std::string dir = test::tempDir("flow_case_lam") + "/case";
  const TriMesh body = test::boxMesh({0, 0, 0}, {1, 1, 1});
  OpenFoamOptions o;
  o.laminar = true;
  o.re = 100;
  writeCase(dir, body, o, planCase(body, o));
  EXPECT_EQ(test::at(readFoamFile(dir + "/constant/turbulenceProperties"), "simulationType"), "laminar");
  EXPECT_EQ(readFoamFile(dir + "/system/fvSchemes").count("divSchemes/div(phi,k)"), 0u);
}

}  // namespace
}  // namespace lm
