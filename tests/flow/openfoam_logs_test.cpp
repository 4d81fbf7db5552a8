// OpenFOAM log and output parsers on canned snippets (the formats of Debian's OpenFOAM v1912).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "levelmorph/openfoam.h"
#include "test_support.h"

namespace lm {
namespace {

const char* kCheckMeshOk = R"(Create polyMesh for time = 0

Time = 0

Mesh stats
    points:           21074
    faces:            54507
    internal faces:   52323
    cells:            16875
    faces per cell:   6.3306667
    boundary patches: 4

Checking geometry...
    Overall domain bounding box (-3.9990232 -3.0005795 -3.0015428) (7.9980464 3.0026957 3.0020214)
    Max aspect ratio = 3.2584787 OK.
    Mesh non-orthogonality Max: 37.261328 average: 10.073156
    Non-orthogonality check OK.
    Face pyramids OK.
    Max skewness = 0.46872855 OK.

Mesh OK.

End
)";

const char* kCheckMeshFailed = R"(Mesh stats
    points:           2000
    faces:            5000
    internal faces:   4000
    cells:            1500
Checking geometry...
    Max aspect ratio = 12.5 OK.
    Mesh non-orthogonality Max: 88.1 average: 12.0
   *Number of severely non-orthogonal (> 70 degrees) faces: 12.
 ***Error in face pyramids: 4 faces are incorrectly oriented.
  <<Writing 4 faces with incorrect orientation to set wrongOrientedFaces
 ***Zero or negative cell volume detected.  Minimum negative volume: -1.2e-07, Number of negative volume cells: 2
    Max skewness = 5.1 OK.

Failed 2 mesh checks.

End
)";

TEST(CheckMeshLog, OkMesh) {
  const CheckMeshReport r = parseCheckMesh(kCheckMeshOk);
  EXPECT_TRUE(r.parsed);
  EXPECT_TRUE(r.ok);
  EXPECT_EQ(r.failedChecks, 0);
  EXPECT_EQ(r.cells, 16875);
  EXPECT_EQ(r.faces, 54507);
  EXPECT_EQ(r.points, 21074);
  EXPECT_DOUBLE_EQ(r.maxNonOrtho, 37.261328);
  EXPECT_DOUBLE_EQ(r.maxSkewness, 0.46872855);
  EXPECT_DOUBLE_EQ(r.maxAspectRatio, 3.2584787);
  EXPECT_TRUE(r.errors.empty());
}

TEST(CheckMeshLog, FailedChecksAreCountedWithTheirLines) {
  const CheckMeshReport r = parseCheckMesh(kCheckMeshFailed);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failedChecks, 2);
  EXPECT_EQ(r.cells, 1500);
  ASSERT_EQ(r.errors.size(), 2u);
  EXPECT_NE(r.errors[0].find("face pyramids"), std::string::npos);
  EXPECT_NE(r.errors[1].find("negative cell volume"), std::string::npos);
  EXPECT_FALSE(parseCheckMesh("Mesh stats\n    cells: 10\n").parsed);  // cut short
}

const char* kSnappyLog = R"(Refined mesh : cells:14643  faces:44905  points:16489
Snapped mesh : cells:14643  faces:44905  points:16489
Adding layers ...
Extruding 700 out of 744 faces (94.086%). Removed extrusion at 0 faces.
Added 2100 out of a maximum of 2232 cells (94.086%).
Extruding 744 out of 744 faces (100%). Removed extrusion at 0 faces.
Layer mesh : cells:16875  faces:54507  points:21074

patch faces    layers   overall thickness
                       [m]       [%]
----- -----    ------   ---       ---
body  744      2.4      0.079     80.5
fins  256      3        0.011     100

Writing 2232 added cells to cellSet addedCells
Finished meshing without any errors
Finished meshing in = 1.94 s.
End
)";

TEST(SnappyLog, CellsAndLayerTable) {
  const SnappyReport r = parseSnappyLog(kSnappyLog);
  EXPECT_TRUE(r.finished);
  EXPECT_EQ(r.cells, 16875);
  EXPECT_DOUBLE_EQ(r.extrudedPercent, 100);
  ASSERT_EQ(r.layerPatches.size(), 2u);
  EXPECT_EQ(r.layerPatches[0].patch, "body");
  EXPECT_EQ(r.layerPatches[0].faces, 744);
  EXPECT_DOUBLE_EQ(r.layerPatches[0].layers, 2.4);
  EXPECT_DOUBLE_EQ(r.layerPatches[0].thicknessPercent, 80.5);
  // Face-weighted: (744 * 0.8 + 256 * 1) / 1000.
  EXPECT_NEAR(layerCoverage(r, 3), (744 * 0.8 + 256) / 1000.0, 1e-12);
  EXPECT_EQ(layerCoverage(r, 0), -1);
}

TEST(SnappyLog, WithoutLayersTheSnappedMeshCounts) {
  const SnappyReport r =
      parseSnappyLog("Refined mesh : cells:100  faces:1 points:1\nSnapped mesh : cells:120  faces:1\n");
  EXPECT_EQ(r.cells, 120);
  EXPECT_FALSE(r.finished);
  EXPECT_EQ(layerCoverage(r, 3), -1);
}

const char* kSolverLog = R"(SIMPLE: no convergence criteria found. Calculations will run for 400 steps.

Time = 399

smoothSolver:  Solving for Ux, Initial residual = 0.0003, Final residual = 1.1e-05, No Iterations 2
GAMG:  Solving for p, Initial residual = 0.003, Final residual = 0.0002, No Iterations 2
ExecutionTime = 24.5 s  ClockTime = 66 s

Time = 400

smoothSolver:  Solving for Ux, Initial residual = 0.00020297096, Final residual = 1.1576004e-05, No Iterations 2
smoothSolver:  Solving for Uy, Initial residual = 0.0015069584, Final residual = 7.2252709e-05, No Iterations 2
GAMG:  Solving for p, Initial residual = 0.0027765241, Final residual = 0.00015070976, No Iterations 2
GAMG:  Solving for p, Initial residual = 0.00049495708, Final residual = 2.9299494e-05, No Iterations 2
time step continuity errors : sum local = 4.569869e-07, global = -5.3742166e-08, cumulative = -3.409405e-05
smoothSolver:  Solving for omega, Initial residual = 3.8739065e-05, Final residual = 1.5702329e-06, No Iterations 2
smoothSolver:  Solving for k, Initial residual = 0.00047672544, Final residual = 2.5357286e-05, No Iterations 2
ExecutionTime = 24.73 s  ClockTime = 67 s

End
)";

TEST(SolverLog, LastIterationAndResiduals) {
  const SolverReport r = parseSolverLog(kSolverLog);
  EXPECT_EQ(r.lastIteration, 400);
  EXPECT_TRUE(r.finished);
  EXPECT_FALSE(r.nan);
  EXPECT_FALSE(r.floatingPointException);
  ASSERT_EQ(r.lastResiduals.size(), 5u);  // Ux Uy p omega k; p's first solve of the iteration
  EXPECT_EQ(r.lastResiduals[2].first, "p");
  EXPECT_DOUBLE_EQ(r.lastResiduals[2].second, 0.0027765241);
  EXPECT_DOUBLE_EQ(r.maxInitialResidual, 0.0027765241);
}

TEST(SolverLog, DivergenceIsDetected) {
  const std::string fpe = R"(Time = 37

smoothSolver:  Solving for Ux, Initial residual = 0.9, Final residual = 0.05, No Iterations 1000
GAMG:  Solving for p, Initial residual = 1, Final residual = 0.8, No Iterations 1000
#0  Foam::error::printStack(Foam::Ostream&) at ??:?
#1  Foam::sigFpe::sigHandler(int) at ??:?
#2  ? in /lib/x86_64-linux-gnu/libc.so.6
#3  Foam::GAMGSolver::scale(Foam::Field<double>&) const at ??:?
Floating point exception (core dumped)
)";
  const SolverReport a = parseSolverLog(fpe);
  EXPECT_TRUE(a.floatingPointException);
  EXPECT_EQ(a.lastIteration, 37);
  EXPECT_FALSE(a.finished);
  const SolverReport b = parseSolverLog(
      "Time = 12\n\nsmoothSolver:  Solving for Ux, Initial residual = nan, Final residual = nan, No Iterations 1000\n");
  EXPECT_TRUE(b.nan);
  EXPECT_TRUE(std::isnan(b.maxInitialResidual));
}

const char* kCoefficientDat =
    "# Force coefficients\n# dragDir       : (1 0 0)\n# Aref          : 7.85093104e-01\n#\n"
    "# Time          \tCd              \tCs              \tCl              \tCmRoll\tCmPitch\tCmYaw\tCd(f)\tCd(r)\n"
    "1\t5.7\t-0.003\t-0.0034\t0\t0\t0\t2.85\t2.85\n"
    "2\t1.5\t-0.001\t-0.001\t0\t0\t0\t0.75\t0.75\n"
    "3\t0.5\t0\t0.01\t0\t0\t0\t0.25\t0.25\n";

TEST(ForceCoeffs, ColumnsByHeaderName) {
  const CoefficientTable t = parseCoefficientDat(kCoefficientDat);
  ASSERT_EQ(t.columns.size(), 9u);
  EXPECT_EQ(t.columns[1], "Cd");
  EXPECT_EQ(t.columns[8], "Cd(r)");  // front and rear halves, not pressure / viscous
  EXPECT_EQ(t.column("Cd"), (std::vector<double>{5.7, 1.5, 0.5}));
  EXPECT_EQ(t.column("Cl"), (std::vector<double>{-0.0034, -0.001, 0.01}));
  EXPECT_TRUE(t.column("Cx").empty());
}

TEST(ForceCoeffs, RestartsAreAppendedInTimeOrder) {
  namespace fs = std::filesystem;
  const std::string dir = test::tempDir("flow_coeffs");
  fs::create_directories(dir + "/postProcessing/forceCoeffs/0");
  fs::create_directories(dir + "/postProcessing/forceCoeffs/3");
  std::ofstream(dir + "/postProcessing/forceCoeffs/0/coefficient.dat") << kCoefficientDat;
  std::ofstream(dir + "/postProcessing/forceCoeffs/3/coefficient.dat")
      << "# Time\tCd\tCs\tCl\n3\t0.45\t0\t0\n4\t0.44\t0\t0\n";
  const CoefficientTable t = readForceCoeffs(dir);
  EXPECT_EQ(t.column("Cd"), (std::vector<double>{5.7, 1.5, 0.45, 0.44}));  // time 3 taken from the restart
  EXPECT_TRUE(readForceCoeffs(dir + "/nothing").rows.empty());
}

WindowCriterion band(int window, double relative) {
  WindowCriterion c;
  c.window = window;
  c.relative = relative;
  return c;
}

TEST(WindowStatistics, WindowMeanAndConvergence) {
  std::vector<double> cd(300, 0.4);
  for (int i = 0; i < 100; ++i) cd[size_t(i)] = 5.0 - i * 0.04;  // start-up transient, outside the window
  WindowStatistics s = windowStatistics(cd, band(100, 0.02));
  EXPECT_NEAR(s.mean, 0.4, 1e-12);
  EXPECT_TRUE(s.converged);
  EXPECT_EQ(s.samples, 100);
  for (int i = 200; i < 300; ++i) cd[size_t(i)] = 0.4 + 0.02 * std::sin(i);  // +-5 %: not converged
  s = windowStatistics(cd, band(100, 0.02));
  EXPECT_FALSE(s.converged);
  EXPECT_NEAR(s.mean, 0.4, 0.005);
  EXPECT_FALSE(windowStatistics(std::vector<double>(50, 0.4), band(100, 0.02)).converged);   // too few samples
  EXPECT_FALSE(windowStatistics(std::vector<double>(100, 0.0), band(100, 0.02)).converged);  // no band at 0
  cd.back() = NAN;
  EXPECT_FALSE(windowStatistics(cd, band(100, 0.02)).finite);
}

// A steady drift inside the band is caught by the half means (the axial cylinder's case: its Cd fell about
// 1.5 % per 100 iterations when the band alone accepted it); oscillations of the same band are not.
TEST(WindowStatistics, DriftInsideTheBandIsNotConverged) {
  std::vector<double> drifting(100), swinging(100);
  for (int i = 0; i < 100; ++i) {
    drifting[size_t(i)] = 1.1 * (1 - 0.015 * i / 99.0);            // band 1.5 %, half means 0.76 % apart
    swinging[size_t(i)] = 1.1 * (1 + 0.0075 * std::sin(0.5 * i));  // band 1.5 %, half means < 0.1 % apart
  }
  const WindowCriterion c = band(100, 0.02);  // the drag default: drift at most 0.25 of the band
  const WindowStatistics d = windowStatistics(drifting, c), w = windowStatistics(swinging, c);
  EXPECT_NEAR(d.drift / d.mean, 0.015 * 50 / 99, 1e-4);  // the half means of a line: half its span apart
  EXPECT_FALSE(d.converged);
  EXPECT_TRUE(w.converged) << w.drift / w.mean;
  WindowCriterion off = c;
  off.drift = 1;  // the band alone, as before the drift check
  EXPECT_TRUE(windowStatistics(drifting, off).converged);
}

// The absolute band: eta near 0.05 swinging by 0.003 is converged at 0.005 absolute, not at 1 % relative;
// at eta 0.8 the relative term (0.008) is the larger one.
TEST(WindowStatistics, AbsoluteBandForAnObjectiveWhoseNoiseDoesNotScale) {
  std::vector<double> low(200), high(200);
  for (int i = 0; i < 200; ++i) {
    low[size_t(i)] = 0.05 + 0.0015 * std::sin(0.3 * i);
    high[size_t(i)] = 0.8 + 0.0035 * std::sin(0.3 * i);
  }
  WindowCriterion c = band(200, 0.01);
  EXPECT_FALSE(windowStatistics(low, c).converged);
  c.absolute = 0.005;
  EXPECT_TRUE(windowStatistics(low, c).converged);
  EXPECT_NEAR(c.allowance(0.8), 0.008, 1e-15);
  EXPECT_TRUE(windowStatistics(high, c).converged);  // band 0.007 < 0.008
  c.relative = 0.001;
  EXPECT_FALSE(windowStatistics(high, c).converged);  // band 0.007 > 0.005
}

// The swing: eta swinging by 0.009 about 0.223 with a period of 50 samples (the coarse square with its exit
// split across the row: 60-80 iterations) fails the band of 0.005 alone, passes with the band widened 2.5x
// as long as its half means agree within 0.25 of 0.005; the same band as a trend (a line) or as a swing
// about a mean that steps by 0.002 half-way does not pass.
TEST(WindowStatistics, SteadySwingAboutASettledMeanPassesWithTheSwing) {
  std::vector<double> swinging(200), trend(200), stepped(200);
  for (int i = 0; i < 200; ++i) {
    swinging[size_t(i)] = 0.223 + 0.0045 * std::sin(2 * std::numbers::pi * i / 50.0);
    trend[size_t(i)] = 0.223 + 0.009 * (i / 199.0 - 0.5);
    stepped[size_t(i)] = swinging[size_t(i)] + (i < 100 ? 0 : 0.002);
  }
  WindowCriterion c = band(200, 0.01);
  c.absolute = 0.005;
  EXPECT_FALSE(windowStatistics(swinging, c).converged);
  c.swing = 2.5;
  const WindowStatistics s = windowStatistics(swinging, c);
  EXPECT_TRUE(s.converged) << s.drift;
  EXPECT_NEAR(s.mean, 0.223, 1e-9);                      // read at the swing's mean (whole periods)
  EXPECT_FALSE(windowStatistics(trend, c).converged);    // half means 0.0045 apart
  EXPECT_FALSE(windowStatistics(stepped, c).converged);  // half means about 0.002 apart
  c.swing = 1.5;
  EXPECT_FALSE(windowStatistics(swinging, c).converged);  // band 0.009 over 1.5 x 0.005
}

TEST(WindowStatistics, FirstConvergedCountIsWhereEveryHistoryFirstSettles) {
  // A transient of 100 samples then constant: with a window of 50 the criterion first holds once the window
  // has left the transient (n = 150 at 2%, whatever comes after); a floor above that moves it to the floor.
  std::vector<double> a(400, 0.4), b(400, 2.0);
  for (int i = 0; i < 100; ++i) a[size_t(i)] = 5.0 - i * 0.04;
  for (int i = 0; i < 180; ++i) b[size_t(i)] = 2.0 + (180 - i) * 0.01;  // settles later
  const WindowCriterion c = band(50, 0.02);
  EXPECT_EQ(firstConvergedCount({{&a, c}}, 0), 150u);
  for (int i = 300; i < 400; ++i) a[size_t(i)] = 0.4 + 0.1 * std::sin(i);  // later noise changes nothing
  EXPECT_EQ(firstConvergedCount({{&a, c}}, 0), 150u);
  EXPECT_EQ(firstConvergedCount({{&a, c}}, 200), 200u);
  const size_t both = firstConvergedCount({{&a, c}, {&b, c}}, 0);
  EXPECT_GT(both, 150u);  // b holds it back
  EXPECT_TRUE(windowStatistics(std::vector<double>(b.begin(), b.begin() + std::ptrdiff_t(both)), c).converged);
  EXPECT_FALSE(windowStatistics(std::vector<double>(b.begin(), b.begin() + std::ptrdiff_t(both - 1)), c).converged);
  EXPECT_EQ(firstConvergedCount({{&a, band(500, 0.02)}}, 0), 0u);  // never: fewer samples than the window
  // Each history is judged by its own criterion: b's band loosened to 20 % (its drift check off) lets the
  // pair settle with a.
  WindowCriterion loose = band(50, 0.2);
  loose.drift = 1;
  EXPECT_EQ(firstConvergedCount({{&a, c}, {&b, loose}}, 0), 150u);
}

TEST(Boundary, FacesPerPatch) {
  const char* text = R"(FoamFile
{
    version     2.0;
    class       polyBoundaryMesh;
    object      boundary;
}
4
(
    inlet
    {
        type            patch;
        nFaces          0;
        startFace       52323;
    }
    outlet
    {
        type            patch;
        nFaces          144;
        startFace       52467;
    }
    sides
    {
        type            patch;
        nFaces          1152;
        startFace       52611;
    }
    body
    {
        type            wall;
        inGroups        1(wall);
        nFaces          744;
        startFace       53763;
    }
)
)";
  const auto p = parseBoundary(text);
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(p[0], (std::pair<std::string, long>{"inlet", 0}));
  EXPECT_EQ(p[3], (std::pair<std::string, long>{"body", 744}));
}

TEST(WallSamples, LargestDisturbanceOverTheWalls) {
  namespace fs = std::filesystem;
  const std::string dir = test::tempDir("flow_walls");
  fs::create_directories(dir + "/postProcessing/wallSamples/100");
  fs::create_directories(dir + "/postProcessing/wallSamples/400");
  std::ofstream(dir + "/postProcessing/wallSamples/100/yMax_U.xy") << "0 2.9 0 0.5 0 0\n";  // older: ignored
  std::ofstream(dir + "/postProcessing/wallSamples/400/yMax_U.xy") << "0 2.9 0 1.01 0 0\n1 2.9 0 0.97 0 0\n";
  std::ofstream(dir + "/postProcessing/wallSamples/400/zMin_U.xy") << "0 0 -2.9 1.0 0.04 0\n";  // cross flow
  EXPECT_NEAR(wallDisturbance(dir), 0.04, 1e-12);
  std::ofstream(dir + "/postProcessing/wallSamples/400/zMin_U.xy") << "0 0 -2.9 1.05 0 0\n";  // speed-up counts
  EXPECT_NEAR(wallDisturbance(dir), 0.05, 1e-12);
  EXPECT_EQ(wallDisturbance(dir + "/none"), -1);
}

}  // namespace
}  // namespace lm
