// Film-cooling domain and case: the flow conditions against isentropic relations, the parent holes against
// their areas, the plate piece against the plate's faces, and the result readers on canned output.
#include "levelmorph/film_cooling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <regex>
#include <sstream>

#include "flow_test_util.h"
#include "levelmorph/error.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/rasterise.h"
#include "test_support.h"

namespace lm {
namespace {

using std::numbers::pi;

TEST(FilmCoolingPlan, MainstreamHasTheReynoldsNumberAndIsentropicState) {
  const FilmCoolingOptions o;
  const FilmCoolingPlan p = planFilmCooling(o);
  // Re = rho U D / mu to the bisection's precision; the static state is isentropic from table 2's totals.
  EXPECT_NEAR(p.rhoInf * p.uInf * p.D / sutherlandViscosity(p.tInf), 1e4, 1e-6);
  EXPECT_NEAR(p.tInf * (1 + 0.2 * p.machInf * p.machInf), 1600, 1e-9);
  EXPECT_NEAR(p.pInf * std::pow(1600 / p.tInf, 3.5), 13.128e5, 1e-6);
  EXPECT_NEAR(p.uInf, p.machInf * std::sqrt(1.4 * kGasConstantAir * p.tInf), 1e-9);
  // D = 1 mm at 13 bar and 1600 K: about 195 m/s, Ma 0.245 (hand calculation with Sutherland's mu).
  EXPECT_NEAR(p.uInf, 195.3, 0.5);
  // Table 2: the density ratio at equal static pressure is T_inf / T_c = 2.26 (the issue: about 2.3).
  EXPECT_NEAR(p.tInf / 700, 2.26, 0.01);
  // The ideal jet expands the plenum's totals to the outlet pressure: energy is conserved.
  const double tJet = p.pInf / (kGasConstantAir * p.rhoJetIdeal);
  EXPECT_NEAR(kCpAir * tJet + 0.5 * p.uJetIdeal * p.uJetIdeal, kCpAir * 700, 1e-6);
  EXPECT_NEAR(p.t, 3.5e-3 * std::sin(35 * pi / 180), 1e-15);
  EXPECT_LT(p.colA, -p.t / std::tan(35 * pi / 180) - p.xTrailing);
  EXPECT_GT(p.colB, p.xTrailing);
  EXPECT_GT(p.xTestEnd, p.colB);
}

// The outlet's pressure closes the channel's x-momentum balance with the planned mainstream at the inlet and
// the coolant's estimate added: checked here with the outlet's velocity found by fixed-point iteration of
// mass and energy (planFilmCooling solves a quadratic), the friction of a 1/7-power-law flat plate.
TEST(FilmCoolingPlan, OutletClosesTheChannelsMomentumBalance) {
  FilmCoolingOptions o;
  auto imbalance = [](const FilmCoolingPlan& p) {
    const double A = p.height * p.halfPitch, hole = 0.125 * pi * p.D * p.D;
    const double m = p.rhoInf * p.uInf * A, mc = p.coolantFlowPlanned;
    const double t0 = (m * 1600 + mc * 700) / (m + mc);
    double u = p.uInf;
    for (int i = 0; i < 100; ++i) u = (m + mc) * kGasConstantAir * (t0 - u * u / (2 * kCpAir)) / (p.pOutlet * A);
    const double L = p.x1 - p.x0;
    const double cf = 0.074 * std::pow(p.rhoInf * p.uInf * L / p.muInf, -0.2);
    const double in = p.pInf * A + m * p.uInf + mc * (mc / (p.rhoJetIdeal * hole)) * std::cos(35 * pi / 180) -
                      0.5 * p.rhoInf * p.uInf * p.uInf * cf * L * p.halfPitch;
    return (p.pOutlet * A + (m + mc) * u - in) / in;
  };
  const FilmCoolingPlan p = planFilmCooling(o);
  EXPECT_NEAR(p.coolantFlowPlanned, kPlannedDischarge * p.massFlowIdeal, 1e-15);
  EXPECT_NEAR(imbalance(p), 0, 1e-12);
  // Table 2: the coolant is about 7 % of the mainstream; the outlet sits about 0.1 bar below pInf (half of
  // it the coolant's acceleration, a fifth the friction, by hand with these formulas).
  EXPECT_NEAR(p.coolantFlowPlanned / (p.rhoInf * p.uInf * p.height * p.halfPitch), 0.066, 0.01);
  EXPECT_GT(p.pOutlet, p.pInf - 0.15e5);
  EXPECT_LT(p.pOutlet, p.pInf - 0.05e5);
  // A target blowing ratio sets the estimate: M times the mainstream's mass flux through the half hole.
  o.conditions.blowingRatio = 0.5;
  const FilmCoolingPlan q = planFilmCooling(o);
  EXPECT_NEAR(q.coolantFlowPlanned, 0.5 * q.rhoInf * q.uInf * 0.125 * pi * 1e-6, 1e-15);
  EXPECT_NEAR(imbalance(q), 0, 1e-12);
  EXPECT_GT(q.pOutlet, p.pOutlet);  // less coolant: closer to pInf
}

TEST(FilmCoolingPlan, PlenumPressureForABlowingRatio) {
  // The inverse of the ideal jet: planning with the pressure found gives back M = cd * G_jet / G_inf.
  FilmCoolingOptions o;
  for (double M : {0.5, 1.0, 2.0}) {
    o.conditions.plenumTotalPressure = plenumPressureForBlowingRatio(o, M, 0.7);
    const FilmCoolingPlan p = planFilmCooling(o);
    EXPECT_NEAR(0.7 * p.rhoJetIdeal * p.uJetIdeal / (p.rhoInf * p.uInf), M, 1e-9) << M;
  }
  // Table 2's own 13.44 bar lies between M = 1 and 2 at cd 0.7 (the issue: about 1.3).
  EXPECT_GT(13.44e5, plenumPressureForBlowingRatio(o, 1.0));
  EXPECT_LT(13.44e5, plenumPressureForBlowingRatio(o, 2.0));
  EXPECT_THROW(plenumPressureForBlowingRatio(o, -1), Error);
  EXPECT_THROW(plenumPressureForBlowingRatio(o, 50), Error);
  // idealBlowingRatio is its inverse at C_D 1 (what the target-M secant steps in).
  for (double M : {0.3, 1.0, 2.5}) EXPECT_NEAR(idealBlowingRatio(o, plenumPressureForBlowingRatio(o, M, 1.0)), M, 1e-9);
}

TEST(FilmCoolingPlan, BadSettingsNameTheField) {
  auto fails = [](auto edit, const std::string& field) {
    FilmCoolingOptions o;
    edit(o);
    try {
      planFilmCooling(o);
      ADD_FAILURE() << "no error for " << field;
    } catch (const Error& e) {
      EXPECT_EQ(e.source(), field) << e.what();
    }
  };
  fails([](FilmCoolingOptions& o) { o.geometry.diameter = -1; }, "diameter");
  fails([](FilmCoolingOptions& o) { o.geometry.inclinationDeg = 5; }, "inclination");
  fails([](FilmCoolingOptions& o) { o.geometry.pitchOverD = 1; }, "pitch");
  fails([](FilmCoolingOptions& o) { o.geometry.downstream = 10; }, "downstream");
  fails([](FilmCoolingOptions& o) { o.geometry.plenumMargin = 16; }, "plenum_margin");
  fails([](FilmCoolingOptions& o) { o.conditions.plenumTotalTemperature = 1700; }, "plenum_total_temperature");
  fails([](FilmCoolingOptions& o) { o.conditions.plenumTotalPressure = 12e5; }, "plenum_total_pressure");
  fails([](FilmCoolingOptions& o) { o.conditions.reynolds = 1e7; }, "reynolds");
  fails([](FilmCoolingOptions& o) { o.conditions.reynolds = NAN; }, "reynolds");
  fails([](FilmCoolingOptions& o) { o.mesh.surfaceLevel = 9; }, "surface_level");
  fails([](FilmCoolingOptions& o) { o.mesh.nearLevel = 7; }, "near_level");
  fails([](FilmCoolingOptions& o) { o.mesh.featureLevel = -1; }, "feature_level");
  fails([](FilmCoolingOptions& o) { o.mesh.nearHeight = 0; }, "near_height");
  fails([](FilmCoolingOptions& o) { o.mesh.lateralSplits = 3; }, "lateral_splits");
  fails([](FilmCoolingOptions& o) { o.mesh.lateralHeight = 0; }, "lateral_height");
  fails([](FilmCoolingOptions& o) { o.iterations = 0; }, "iterations");
  fails([](FilmCoolingOptions& o) { o.conditions.blowingRatio = NAN; }, "blowing_ratio");
  fails([](FilmCoolingOptions& o) { o.conditions.blowingRatio = -1; }, "blowing_ratio");
  fails([](FilmCoolingOptions& o) { o.blowingRatioTolerance = 0; }, "blowing_ratio_tolerance");
  fails([](FilmCoolingOptions& o) { o.maxPressureCorrections = -1; }, "max_pressure_corrections");
  fails([](FilmCoolingOptions& o) { o.tolerance = 0; }, "tolerance");
  fails([](FilmCoolingOptions& o) { o.etaAbsoluteTolerance = -0.1; }, "eta_absolute_tolerance");
  fails([](FilmCoolingOptions& o) { o.warmMinIterations = -1; }, "warm_min_iterations");
  fails([](FilmCoolingOptions& o) { o.drift = 0; }, "drift");
  fails([](FilmCoolingOptions& o) { o.swing = 0.5; }, "swing");
  FilmCoolingMesh m;
  EXPECT_THROW(applyFilmCoolingPreset(m, "huge"), Error);
}

// Volume of a solid inside the plate (0 >= y >= -t), rasterised at D/40.
double volumeInPlate(const Solid& hole, const FilmCoolingPlan& p) {
  const Solid slab = Solid::box({0.05, p.t, 0.05}).translated({0, -0.5 * p.t, 0});
  LatticeOptions lat;
  lat.voxel = p.D / 40;
  return analyse(extractSurface(rasterise(hole & slab, lat))).volume;
}

TEST(FilmCoolingHole, ParentsHaveTheRoundHolesArea) {
  // Between the plate's two parallel faces an oblique prism of cross-section A along the axis holds
  // A * L, whatever its inclination. Tolerance 1%: the extracted surface of a D/40 lattice, whose error
  // at a curved or sharp edge is a fraction of a voxel over the hole's perimeter.
  const FilmCoolingOptions o;
  const FilmCoolingPlan p = planFilmCooling(o);
  const double expected = 0.25 * pi * p.D * p.D * 3.5 * p.D;
  for (const auto& s : filmCoolingHoleShapes())
    EXPECT_NEAR(volumeInPlate(filmCoolingHole(o.geometry, s, false), p), expected, 0.01 * expected) << s;
  // With the shape only in the exit part, the volume is the same: the areas are equal.
  for (const auto& s : filmCoolingHoleShapes())
    EXPECT_NEAR(volumeInPlate(filmCoolingHole(o.geometry, s, true), p), expected, 0.01 * expected) << s;
  EXPECT_THROW(filmCoolingHole(o.geometry, "hexagon"), Error);
}

TEST(FilmCoolingHole, TriangleVertexPointsUpstreamAndTheHoleIsSymmetric) {
  // On y = 0 a cross-section offset u across the axis (in the x-y plane) lands at x = -u / sin(a): the
  // triangle's vertex (u = 2 r_in upstream-up) at -1.356 D, its base (u = -r_in) at +0.678 D.
  const FilmCoolingOptions o;
  const double D = o.geometry.diameter, s = std::sqrt(pi / std::sqrt(3.0)) * D, rin = s / (2 * std::sqrt(3.0));
  const double sa = std::sin(35 * pi / 180);
  const Solid tri = filmCoolingHole(o.geometry, "triangle", false);
  const Solid skin = Solid::box({0.05, D / 40, 0.05}).translated({0, -D / 80, 0});  // a thin layer under y = 0
  LatticeOptions lat;
  lat.voxel = D / 80;
  const TriMesh m = extractSurface(rasterise(tri & skin, lat));
  const BBox b = m.bounds();
  EXPECT_NEAR(b.lo.x, -2 * rin / sa, 0.05 * D);  // 0.05 D: the layer's thickness at 35 degrees, plus voxels
  EXPECT_NEAR(b.hi.x, rin / sa, 0.05 * D);
  EXPECT_NEAR(b.lo.z, -b.hi.z, 0.02 * D);
}

TEST(FilmCoolingPlatePiece, FacesLieOnThePlateAndTheHoleIsCut) {
  FilmCoolingOptions o;
  const FilmCoolingPlan p = planFilmCooling(o);
  LatticeOptions lat;
  lat.voxel = p.D / 32;
  const TriMesh hole = extractSurface(rasterise(filmCoolingHole(o.geometry, "circle"), lat));
  const TriMesh piece = filmCoolingPlatePiece(hole, p);
  const MeshStats st = analyse(piece);
  EXPECT_TRUE(st.watertight());
  EXPECT_EQ(st.genus, 1);  // a slab with one hole through it
  // Every vertex lies inside the plate; the top and bottom faces are exact planes (float rounding of
  // the samples: 1e-6 of a voxel is far below snappyHexMesh's merge tolerance).
  long top = 0, bottom = 0;
  for (const Vec3& v : piece.vertices) {
    EXPECT_GE(v.y, -p.t - 1e-9);
    EXPECT_LE(v.y, 1e-9);
    top += std::fabs(v.y) < 1e-6 * lat.voxel;
    bottom += std::fabs(v.y + p.t) < 1e-6 * lat.voxel;
  }
  EXPECT_GT(top, 100);
  EXPECT_GT(bottom, 100);
  // Its volume is the box's less the hole's A * L (1%, as above).
  const BBox b = piece.bounds();
  const Vec3 s = b.size();
  const double holeVolume = 0.25 * pi * p.D * p.D * 3.5 * p.D;
  EXPECT_NEAR(st.volume, s.x * s.y * s.z - holeVolume, 0.01 * holeVolume);
}

TEST(FilmCoolingPlatePiece, HolesThatDoNotCrossThePlateOrLeaveTheColumnAreRefused) {
  const FilmCoolingOptions o;
  const FilmCoolingPlan p = planFilmCooling(o);
  const TriMesh shallow = test::boxMesh({-0.5 * p.D, -0.5 * p.t, 0}, {0.5 * p.D, p.D, 0.5 * p.D});
  EXPECT_THROW(filmCoolingPlatePiece(shallow, p), Error);
  const TriMesh wide = test::boxMesh({p.colA - p.D, -2 * p.t, -0.5 * p.D}, {p.colB, p.D, 0.5 * p.D});
  EXPECT_THROW(filmCoolingPlatePiece(wide, p), Error);
  EXPECT_THROW(filmCoolingPlatePiece(TriMesh{}, p), Error);
}

// The round hole's plate piece on a D/16 lattice: what the case-writing tests mesh.
TriMesh roundPlatePiece(const FilmCoolingOptions& o, const FilmCoolingPlan& p) {
  LatticeOptions lat;
  lat.voxel = p.D / 16;
  return filmCoolingPlatePiece(extractSurface(rasterise(filmCoolingHole(o.geometry, "circle"), lat)), p, 16);
}

// The snappyHexMeshDict of the case written for `o` into `dir`, parsed.
auto writtenSnappyDict(const std::string& dir, const TriMesh& piece, const FilmCoolingOptions& o) {
  writeFilmCoolingCase(dir, piece, o, planFilmCooling(o));
  return test::readFoamFile(dir + "/system/snappyHexMeshDict");
}

// A snappyHexMeshDict vector such as a box's min or max: "(x y z)".
std::array<double, 3> xyzOf(const std::string& vector) {
  std::istringstream in(vector.substr(1));
  std::array<double, 3> v{0, 0, 0};
  in >> v[0] >> v[1] >> v[2];
  return v;
}

// The near-field box is written only when it is finer than the jet box, over the exit to nearLength D past
// the trailing edge and nearHeight D high, and it is part of the evaluator's name (a store must not mix it).
TEST(FilmCoolingCase, NearFieldBoxOnlyWhenFinerThanTheJetBox) {
  FilmCoolingOptions o;
  applyFilmCoolingPreset(o.mesh, "tiny");
  const FilmCoolingPlan p = planFilmCooling(o);
  const TriMesh piece = roundPlatePiece(o, p);
  const auto a = writtenSnappyDict(test::tempDir("fc_near_plain"), piece, o);
  EXPECT_EQ(a.count("geometry/near/type"), 0u);
  EXPECT_EQ(a.count("castellatedMeshControls/refinementRegions/near/levels"), 0u);
  const std::string plainName = FilmCoolingEvaluator(o).name();

  o.mesh.nearLevel = o.mesh.jetLevel + 1;
  o.mesh.nearLength = 4;
  o.mesh.nearHeight = 0.5;
  const auto b = writtenSnappyDict(test::tempDir("fc_near"), piece, o);
  EXPECT_EQ(test::at(b, "geometry/near/type"), "searchableBox");
  EXPECT_EQ(test::at(b, "castellatedMeshControls/refinementRegions/near/levels"),
            "((1e15 " + std::to_string(o.mesh.nearLevel) + "))");
  const auto [x, y, z] = xyzOf(test::at(b, "geometry/near/max"));
  EXPECT_GT(z, p.halfPitch);
  EXPECT_NEAR(x, p.xTrailing + 4 * p.D, 1e-9 * p.D);
  EXPECT_NEAR(y, 0.5 * p.D, 1e-9 * p.D);
  const std::string nearName = FilmCoolingEvaluator(o).name();
  EXPECT_NE(nearName, plainName);
  EXPECT_NE(nearName.find(":near=1/4/0.5"), std::string::npos) << nearName;
  // At the jet box's level it refines nothing more: neither written nor named.
  o.mesh.nearLevel = o.mesh.jetLevel;
  EXPECT_EQ(FilmCoolingEvaluator(o).name(), plainName);
}

// The exit's near field split across the row: a directional refinement (z only) of the cells at the
// near-field box's level, from 1.5 D upstream of the exit centre to lateralLength D past the trailing edge,
// lateralHeight D high, lateralWidth D across; named in the evaluator, and absent with lateralSplits 0 (tiny).
TEST(FilmCoolingCase, LateralSplitOfTheNearFieldOnlyAcrossTheRow) {
  FilmCoolingOptions o;
  applyFilmCoolingPreset(o.mesh, "tiny");
  EXPECT_EQ(o.mesh.lateralSplits, 0);
  const FilmCoolingPlan p = planFilmCooling(o);
  const TriMesh piece = roundPlatePiece(o, p);
  const auto a = writtenSnappyDict(test::tempDir("fc_lateral_plain"), piece, o);
  EXPECT_EQ(a.count("geometry/lateral/type"), 0u);
  const std::string plainName = FilmCoolingEvaluator(o).name();
  EXPECT_EQ(plainName.find(":lateral="), std::string::npos) << plainName;

  o.mesh.nearLevel = o.mesh.jetLevel + 1;
  o.mesh.lateralSplits = 1;
  o.mesh.lateralLength = 3;
  o.mesh.lateralHeight = 0.25;
  o.mesh.lateralWidth = 1;
  const auto b = writtenSnappyDict(test::tempDir("fc_lateral"), piece, o);
  EXPECT_EQ(test::at(b, "geometry/lateral/type"), "searchableBox");
  const std::string lvl = std::to_string(o.mesh.nearLevel);
  EXPECT_EQ(test::at(b, "castellatedMeshControls/refinementRegions/lateral/levelIncrement"),
            "(" + lvl + " " + lvl + " (0 0 1))");
  const auto [x0, y0, z0] = xyzOf(test::at(b, "geometry/lateral/min"));
  const auto [x1, y1, z1] = xyzOf(test::at(b, "geometry/lateral/max"));
  EXPECT_NEAR(x0, -1.5 * p.D, 1e-9 * p.D);
  EXPECT_NEAR(y0, 0, 1e-9 * p.D);
  EXPECT_LT(z0, 0);  // across the centre plane
  EXPECT_NEAR(x1, p.xTrailing + 3 * p.D, 1e-9 * p.D);
  EXPECT_NEAR(y1, 0.25 * p.D, 1e-9 * p.D);
  EXPECT_NEAR(z1, p.D, 1e-9 * p.D);  // 1 D from the centre plane, short of the half pitch's 1.5 D
  const std::string name = FilmCoolingEvaluator(o).name();
  EXPECT_NE(name.find(":lateral=1/3/0.25/1"), std::string::npos) << name;
  // As wide as the half pitch or wider: the box goes past the half-pitch plane.
  o.mesh.lateralWidth = 1.5;
  const auto c = writtenSnappyDict(test::tempDir("fc_lateral_wide"), piece, o);
  EXPECT_GT(xyzOf(test::at(c, "geometry/lateral/max"))[2], p.halfPitch);
}

// The plate piece's feature edges (the exit rim) get featureLevel when it is finer than the surface level,
// the surface keeps its own level, and the setting is part of the evaluator's name; at or below the surface
// level the edges get the surface level, as before the setting existed, and the name is unchanged.
TEST(FilmCoolingCase, FeatureEdgeLevelOnlyWhenFinerThanTheSurface) {
  FilmCoolingOptions o;
  applyFilmCoolingPreset(o.mesh, "tiny");
  o.mesh.featureLevel = 0;
  const FilmCoolingPlan p = planFilmCooling(o);
  const TriMesh piece = roundPlatePiece(o, p);
  auto written = [&](const std::string& name) {
    const std::string dir = test::tempDir(name);
    writeFilmCoolingCase(dir, piece, o, p);
    return test::readFoamFile(dir + "/system/snappyHexMeshDict");
  };
  auto level = [](const std::map<std::string, std::string>& d) {
    const std::string f = test::at(d, "castellatedMeshControls/features");
    EXPECT_NE(f.find("\"plate.eMesh\""), std::string::npos) << f;
    std::smatch m;
    EXPECT_TRUE(std::regex_search(f, m, std::regex("level\\s+([0-9]+)\\s*;"))) << f;
    return m.size() > 1 ? std::stoi(m[1]) : -1;
  };
  const auto plain = written("fc_feature_plain");
  EXPECT_EQ(level(plain), o.mesh.surfaceLevel);
  const std::string plainName = FilmCoolingEvaluator(o).name();

  o.mesh.featureLevel = o.mesh.surfaceLevel + 2;
  const auto fine = written("fc_feature_fine");
  EXPECT_EQ(level(fine), o.mesh.surfaceLevel + 2);
  const std::string surface = std::to_string(o.mesh.surfaceLevel);
  EXPECT_EQ(test::at(fine, "castellatedMeshControls/refinementSurfaces/plate/level"),
            "(" + surface + " " + surface + ")");
  const std::string fineName = FilmCoolingEvaluator(o).name();
  EXPECT_NE(fineName.find(":feature=" + std::to_string(o.mesh.surfaceLevel + 2)), std::string::npos) << fineName;

  o.mesh.featureLevel = o.mesh.surfaceLevel;
  EXPECT_EQ(level(written("fc_feature_same")), o.mesh.surfaceLevel);
  EXPECT_EQ(FilmCoolingEvaluator(o).name(), plainName);
}

// The pressure-velocity coupling as written in fvSolution: SIMPLEC (the default) without field relaxation,
// 0.9 on the equations and T bounded in its start; SIMPLE with the relaxation its earlier cases had. Their
// numbers differ (docs/FLOW.md, "SIMPLEC"), so the name tells a store which one ran.
TEST(FilmCoolingCase, SimplecOrSimpleAsChosenAndNamed) {
  FilmCoolingOptions o;
  applyFilmCoolingPreset(o.mesh, "tiny");
  const FilmCoolingPlan p = planFilmCooling(o);
  const TriMesh piece = roundPlatePiece(o, p);
  std::string dir;
  auto written = [&](const std::string& name) {
    dir = test::tempDir(name);
    writeFilmCoolingCase(dir, piece, o, p);
    return test::readFoamFile(dir + "/system/fvSolution");
  };
  ASSERT_TRUE(o.simplec);
  const auto c = written("fc_simplec");
  // Its start bounded in T by half the coolant's and 1.5 times the hot gas's total temperature (700, 1600 K).
  const auto limit = test::readFoamFile(dir + "/constant/fvOptions");
  EXPECT_EQ(test::at(limit, "limitT/type"), "limitTemperature");
  EXPECT_EQ(test::at(limit, "limitT/selectionMode"), "all");
  EXPECT_DOUBLE_EQ(std::stod(test::at(limit, "limitT/min")), 350);
  EXPECT_DOUBLE_EQ(std::stod(test::at(limit, "limitT/max")), 2400);
  EXPECT_EQ(test::at(c, "SIMPLE/consistent"), "yes");
  EXPECT_EQ(test::at(c, "relaxationFactors/fields/p"), "1");
  EXPECT_EQ(test::at(c, "relaxationFactors/fields/rho"), "1");
  for (const char* eq : {"U", "h", "\"(k|omega)\""})
    EXPECT_EQ(test::at(c, std::string("relaxationFactors/equations/") + eq), "0.9") << eq;
  const std::string simplecName = FilmCoolingEvaluator(o).name();
  EXPECT_NE(simplecName.find(":simplec"), std::string::npos) << simplecName;

  o.simplec = false;
  const auto s = written("fc_simple");
  EXPECT_FALSE(std::filesystem::exists(dir + "/constant/fvOptions"));
  EXPECT_EQ(test::at(s, "SIMPLE/consistent"), "no");
  EXPECT_EQ(test::at(s, "relaxationFactors/fields/p"), "0.3");
  EXPECT_EQ(test::at(s, "relaxationFactors/fields/rho"), "0.1");
  for (const char* eq : {"U", "h", "\"(k|omega)\""})
    EXPECT_EQ(test::at(s, std::string("relaxationFactors/equations/") + eq), "0.7") << eq;
  EXPECT_EQ(FilmCoolingEvaluator(o).name().find(":simplec"), std::string::npos);
}

// The window criterion decides where eta and the mass flow are read, so a store refuses to mix criteria: the
// window and the bands are named when they are not the defaults (default names are as before they existed);
// the drift check moves a converged result only within the band and is not named; the swing is named when on.
TEST(FilmCoolingEvaluator, WindowCriterionIsNamedWhenNotTheDefault) {
  FilmCoolingOptions o;
  const std::string plain = FilmCoolingEvaluator(o).name();
  EXPECT_EQ(plain.find(":tol="), std::string::npos) << plain;
  EXPECT_EQ(plain.find(":avg="), std::string::npos) << plain;
  o.etaAbsoluteTolerance = 0;
  EXPECT_NE(FilmCoolingEvaluator(o).name().find(":tol=0.01/0"), std::string::npos) << FilmCoolingEvaluator(o).name();
  o = {};
  o.averageWindow = 100;
  EXPECT_NE(FilmCoolingEvaluator(o).name().find(":avg=100"), std::string::npos);
  o = {};
  o.drift = 1;
  EXPECT_EQ(FilmCoolingEvaluator(o).name(), plain);
  // The swing is named whenever it is on, as it is by default: stores read by the band alone do not resume.
  EXPECT_NE(plain.find(":swing=2.5"), std::string::npos) << plain;
  o = {};
  o.swing = 1;
  EXPECT_EQ(FilmCoolingEvaluator(o).name().find(":swing"), std::string::npos);
}

// The presets' measured rim, near-field and lateral settings (docs/FLOW.md, "Mesh levels and repeatability",
// "Two splits across the row"): coarse, medium and fine refine the exit rim one level past their surface,
// have the near-field box and split the exit's cells twice across the row; tiny, meshed and timed without
// them, has none.
TEST(FilmCoolingCase, PresetsRimAndNearFieldAsMeasured) {
  for (const std::string& name : filmCoolingPresetNames()) {
    FilmCoolingMesh m;
    applyFilmCoolingPreset(m, name);
    const bool tiny = name == "tiny";
    EXPECT_EQ(std::max(m.surfaceLevel, m.featureLevel), m.surfaceLevel + (tiny ? 0 : 1)) << name;
    EXPECT_EQ(m.nearLevel > m.jetLevel, !tiny) << name;
    EXPECT_EQ(m.lateralSplits, tiny ? 0 : 2) << name;  // the exit split twice across the row (docs/FLOW.md)
  }
  FilmCoolingMesh defaults, coarse;
  applyFilmCoolingPreset(coarse, "coarse");
  EXPECT_EQ(coarse.featureLevel, defaults.featureLevel);
  EXPECT_EQ(coarse.nearLevel, defaults.nearLevel);
}

// The grid study's levels (coarse, medium, fine) are one refinement family: only the background cells
// change, 1.5x and 2x across D, and the channel's first row shrinks with them (so does every refined cell,
// the levels being relative to the background's).
TEST(FilmCoolingCase, StudyPresetsAreOneRefinementFamily) {
  FilmCoolingMesh c, m, f;
  applyFilmCoolingPreset(c, "coarse");
  applyFilmCoolingPreset(m, "medium");
  applyFilmCoolingPreset(f, "fine");
  EXPECT_EQ(m.cellsPerD, 1.5 * c.cellsPerD);
  EXPECT_EQ(f.cellsPerD, 2 * c.cellsPerD);
  for (const FilmCoolingMesh* x : {&m, &f}) {
    EXPECT_EQ(x->surfaceLevel, c.surfaceLevel);
    EXPECT_EQ(x->featureLevel, c.featureLevel);
    EXPECT_EQ(x->jetLevel, c.jetLevel);
    EXPECT_EQ(x->nearLevel, c.nearLevel);
    EXPECT_EQ(x->lateralSplits, c.lateralSplits);
    EXPECT_EQ(x->holeLayers, c.holeLayers);
  }
  // First row of a geometric grading of n cells, last/first = g, across the channel height.
  auto first = [](const FilmCoolingMesh& x) {
    const double r = std::pow(x.wallGrading, 1.0 / (x.channelCellsY - 1));
    return (r - 1) / (std::pow(r, x.channelCellsY) - 1);
  };
  EXPECT_GT(first(c), first(m));
  EXPECT_NEAR(first(m) / first(f), 4.0 / 3, 0.02);  // medium to fine: the cells' ratio across D, within 1.5 %
}

TEST(FilmCoolingResults, FieldValueHistoriesAcrossRestarts) {
  const std::string dir = test::tempDir("fc_fieldvalue");
  for (const char* t : {"0", "1000"}) {
    std::filesystem::create_directories(dir + "/postProcessing/wallTemperature/" + t);
    std::ofstream f(dir + "/postProcessing/wallTemperature/" + t + "/surfaceFieldValue.dat");
    f << "# Region type : patch testSurface\n# Faces  : 120\n# Area   : 1.2e-05\n# Time          \tareaAverage(T)\n";
    if (std::string(t) == "0")
      f << "1\t1500\n2\t1490.5\n1000\t1450\n";
    else
      f << "1000\t1450\n1001\t1449\n";
  }
  const FieldValueTable t = readFieldValues(dir, "wallTemperature");
  ASSERT_EQ(t.columns.size(), 2u);
  const auto T = t.column("areaAverage(T)");
  ASSERT_EQ(T.size(), 4u);  // the restart's first line repeats iteration 1000: kept once
  EXPECT_DOUBLE_EQ(T[1], 1490.5);
  EXPECT_DOUBLE_EQ(T[3], 1449);
  EXPECT_TRUE(t.column("sum(phi)").empty());
}

TEST(FilmCoolingResults, EffectivenessFromASampledSurface) {
  // Two rows of D x D squares (z in [0, D] and [D, 2D]) from the trailing edge to x/D = 16, with eta =
  // (1600 - T) / 900 of 0.5 on the centre row and 0.1 on the other.
  FilmCoolingOptions o;
  const FilmCoolingPlan p = planFilmCooling(o);
  const std::string path = test::tempDir("fc_vtk") + "/T_testSurface.vtk";
  {
    std::ofstream f(path);
    f.precision(17);
    const int nx = 16;
    f << "# vtk DataFile Version 2.0\nsampled\nASCII\nDATASET POLYDATA\nPOINTS " << (nx + 1) * 3 << " float\n";
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i <= nx; ++i) f << p.xTrailing + i * p.D << " 0 " << k * p.D << "\n";
    f << "POLYGONS " << 2 * nx << " " << 2 * nx * 5 << "\n";
    for (int k = 0; k < 2; ++k)
      for (int i = 0; i < nx; ++i) {
        const int a = k * (nx + 1) + i;
        f << "4 " << a << " " << a + 1 << " " << a + nx + 2 << " " << a + nx + 1 << "\n";
      }
    f << "CELL_DATA " << 2 * nx << "\nFIELD attributes 1\nT 1 " << 2 * nx << " float\n";
    for (int k = 0; k < 2; ++k)
      for (int i = 0; i < nx; ++i) f << (k == 0 ? 1600 - 0.5 * 900 : 1600 - 0.1 * 900) << "\n";
  }
  const SurfaceFaces s = readVtkSurface(path, "T");
  ASSERT_EQ(s.areas.size(), 32u);
  EXPECT_NEAR(s.areas[0], p.D * p.D, 1e-12 * p.D * p.D);  // double rounding only
  const EffectivenessProfile e = effectiveness(s, p, o, 1.0);
  // x/D in [0, 15]: faces whose centres lie in it (15 of each row), area weighted.
  EXPECT_NEAR(e.areaAverage, 0.3, 1e-9);
  EXPECT_NEAR(e.area, 30 * p.D * p.D, 1e-12 * p.D * p.D);
  EXPECT_NEAR(e.min, 0.1, 1e-9);
  EXPECT_NEAR(e.max, 0.5, 1e-9);
  ASSERT_EQ(e.xOverD.size(), 15u);
  for (size_t i = 0; i < e.xOverD.size(); ++i) {
    EXPECT_NEAR(e.lateral[i], 0.3, 1e-9);
    EXPECT_NEAR(e.centreline[i], 0.5, 1e-9);
  }
  EXPECT_THROW(readVtkSurface(path, "U"), Error);
  EXPECT_THROW(readVtkSurface(path + ".missing", "T"), Error);
}

}  // namespace
}  // namespace lm
