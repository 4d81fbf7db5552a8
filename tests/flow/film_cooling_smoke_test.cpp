// The film-cooling case end to end on the "tiny" mesh (about 2-3 thousand cells, 300 iterations, under a
// minute): the objectives exist and obey the bounds an adiabatic wall and a converged solution must.
// The accuracy checks against published data are in film_cooling_slowtest.cpp. Needs Debian's openfoam.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "levelmorph/film_cooling.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/rasterise.h"
#include "test_support.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

std::string holeStl(const FilmCoolingGeometry& g, const std::string& shape, const std::string& path) {
  LatticeOptions lat;
  lat.voxel = g.diameter / 32;
  writeStl(path, extractSurface(rasterise(filmCoolingHole(g, shape), lat)));
  return path;
}

TEST(FilmCoolingSmoke, TinyRoundHoleEndToEnd) {
  FilmCoolingOptions o;
  applyFilmCoolingPreset(o.mesh, "tiny");
  o.iterations = 300;
  o.averageWindow = 100;
  const std::string dir = test::tempDir("fc_smoke");
  const std::string stl = holeStl(o.geometry, "circle", dir + "/round.stl");
  FilmCoolingEvaluator ev(o);
  const Evaluation e = ev.evaluate(stl, dir + "/case", 0);
  ASSERT_TRUE(e.ok()) << e.reason;
  const double eta = e.objectives.at("eta"), mdot = e.objectives.at("mdot");
  // eq. 6 on an adiabatic wall lies between 0 and 1; the 1% margin is the recovery temperature (the wall
  // sits at T + r U^2 / 2 cp, about 1% of the 900 K difference at Ma 0.25).
  EXPECT_GT(eta, 0.0);
  EXPECT_LT(eta, 1.0);
  EXPECT_GE(e.diagnostics.at("eta_min"), -0.01);
  EXPECT_LE(e.diagnostics.at("eta_max"), 1.01);
  const FilmCoolingPlan p = planFilmCooling(o);
  // The plate upstream of the hole, under the hot gas alone: an adiabatic wall there lies between the gas's
  // total temperature (eta 0, a recovery factor of 1) and its static one (a recovery factor of 0).
  const double tHot = o.conditions.crossflowTotalTemperature, tCold = o.conditions.plenumTotalTemperature;
  EXPECT_GT(e.diagnostics.at("eta_upstream_plate"), 0.0);
  EXPECT_LT(e.diagnostics.at("eta_upstream_plate"), (tHot - p.tInf) / (tHot - tCold));
  // The coolant passes less than the ideal isentropic jet and more than a tenth of it.
  EXPECT_GT(mdot, 0.1 * p.massFlowIdeal);
  EXPECT_LT(mdot, p.massFlowIdeal);
  EXPECT_NEAR(e.diagnostics.at("discharge_coefficient"), mdot / p.massFlowIdeal, 0.05);
  // The bounds on a converged case: mass within 0.5%, energy within 1%.
  EXPECT_LT(e.diagnostics.at("mass_imbalance"), 0.005);
  EXPECT_LT(e.diagnostics.at("energy_imbalance"), 0.01);
  EXPECT_GT(e.diagnostics.at("cells"), 1000);
  EXPECT_GE(e.diagnostics.at("iterations"), 300);
  // The case is an ordinary OpenFOAM case: kept, with its patches named, rerunnable.
  const std::string boundary = [&] {
    std::ifstream in(dir + "/case/constant/polyMesh/boundary");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  for (const char* patch : {"crossflowInlet", "plenumInlet", "outlet", "symmetryCentre", "symmetryPitch", "testSurface",
                            "plateUpstream", "plenumWalls", "top"})
    EXPECT_NE(boundary.find(patch), std::string::npos) << patch;
  for (const char* f : {"Allrun", "case.foam", "eta_profile.csv", "log.rhoSimpleFoam", "constant/triSurface/plate.stl",
                        "postProcessing/wallTemperature/0/surfaceFieldValue.dat"})
    EXPECT_TRUE(fs::exists(dir + "/case/" + f)) << f;
}

TEST(FilmCoolingSmoke, TinyRoundHoleReachesATargetBlowingRatio) {
  // A target M: the plenum pressure is estimated (C_D 0.7), solved, corrected by the secant and solved
  // again until the measured M is within the tolerance (10% here to keep the quick test to two or three
  // tiny solves; the evaluator's default is 3%). The result records the pressure it ran at and each try.
  FilmCoolingOptions o;
  applyFilmCoolingPreset(o.mesh, "tiny");
  o.iterations = 300;
  o.averageWindow = 100;
  o.conditions.blowingRatio = 0.8;
  o.blowingRatioTolerance = 0.10;
  const std::string dir = test::tempDir("fc_smoke_m");
  const std::string stl = holeStl(o.geometry, "circle", dir + "/round.stl");
  const Evaluation e = FilmCoolingEvaluator(o).evaluate(stl, dir + "/case", 0);
  ASSERT_TRUE(e.ok()) << e.reason;
  EXPECT_TRUE(e.note.empty()) << e.note;
  EXPECT_NEAR(e.diagnostics.at("blowing_ratio"), 0.8, 0.10 * 0.8);
  const int tries = int(e.diagnostics.at("pressure_corrections"));
  EXPECT_GE(tries, 1);  // the C_D 0.7 estimate misses the tiny mesh's jet (C_D about 0.45 at this M)
  EXPECT_LE(tries, o.maxPressureCorrections);
  // The first try ran at the estimate; the case kept is the last one, at the recorded pressure.
  EXPECT_GT(std::fabs(e.diagnostics.at("blowing_ratio_try0") / 0.8 - 1), 0.10);
  // The case written last (its levelmorph_case.json, what Allrun reruns) holds the final pressure.
  const double p0 = e.diagnostics.at("plenum_total_pressure");
  EXPECT_TRUE(fs::exists(dir + "/case/log.try0.rhoSimpleFoam"));
  const std::string json = [&] {
    std::ifstream in(dir + "/case/levelmorph_case.json");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  EXPECT_NE(json.find("\"plenum_total_pressure\": " + std::to_string(long(p0)).substr(0, 5)), std::string::npos)
      << json.substr(0, 400);
}

// Issue 15's warm start in the film-cooling case: the square parent started from the round hole's solution
// (mapped onto its own mesh) scores what its cold start scores within the window criterion (the band of
// either objective: eta max(1 %, 0.005), mdot 1 %; a converged result is only defined that well), in
// fewer iterations, and records where it started from.
TEST(FilmCoolingSmoke, SquareStartsFromTheRoundHolesSolution) {
  FilmCoolingOptions o;
  applyFilmCoolingPreset(o.mesh, "tiny");
  o.iterations = 300;
  o.averageWindow = 100;
  o.warmMinIterations = 100;
  const std::string dir = test::tempDir("fc_smoke_warm");
  FilmCoolingEvaluator ev(o);
  ASSERT_TRUE(ev.takesStartHints());
  const Evaluation round = ev.evaluate(holeStl(o.geometry, "circle", dir + "/round.stl"), dir + "/round", 0);
  ASSERT_TRUE(round.ok()) << round.reason;
  const std::string square = holeStl(o.geometry, "square", dir + "/square.stl");
  const Evaluation cold = ev.evaluate(square, dir + "/cold", 0);
  const Evaluation warm = ev.evaluateFrom(square, dir + "/warm", 0, StartHint{dir + "/round"});
  ASSERT_TRUE(cold.ok()) << cold.reason;
  ASSERT_TRUE(warm.ok()) << warm.reason;
  EXPECT_EQ(cold.diagnostics.at("warm_start"), 0);
  EXPECT_EQ(warm.diagnostics.at("warm_start"), 1);
  EXPECT_EQ(warm.startedFrom.rfind(fs::absolute(dir + "/round").string() + "/", 0), 0u) << warm.startedFrom;
  EXPECT_EQ(warm.diagnostics.at("min_iterations"), 100);
  EXPECT_EQ(warm.diagnostics.at("converged"), 1) << warm.note;
  std::printf(
      "square: cold eta %.5f mdot %.5g in %.0f iterations; warm from the round hole eta %.5f mdot %.5g in %.0f\n",
      cold.objectives.at("eta"), cold.objectives.at("mdot"), cold.diagnostics.at("iterations"),
      warm.objectives.at("eta"), warm.objectives.at("mdot"), warm.diagnostics.at("iterations"));
  EXPECT_LT(warm.diagnostics.at("iterations"), cold.diagnostics.at("iterations"));
  const double eta = cold.objectives.at("eta"), mdot = cold.objectives.at("mdot");
  EXPECT_NEAR(warm.objectives.at("eta"), eta, std::max(o.tolerance * eta, o.etaAbsoluteTolerance));
  EXPECT_NEAR(warm.objectives.at("mdot"), mdot, o.tolerance * mdot);
  // Warm starts off: the hint is ignored.
  o.warmStart = false;
  EXPECT_FALSE(FilmCoolingEvaluator(o).takesStartHints());
}

TEST(FilmCoolingSmoke, AHoleThatMissesThePlenumIsAFailedEvaluation) {
  FilmCoolingOptions o;
  applyFilmCoolingPreset(o.mesh, "tiny");
  const std::string dir = test::tempDir("fc_blind");
  // A blind hole: it stops halfway through the plate.
  const FilmCoolingPlan p = planFilmCooling(o);
  LatticeOptions lat;
  lat.voxel = p.D / 32;
  const Solid blind =
      filmCoolingHole(o.geometry, "circle") & Solid::box({0.05, 0.05, 0.05}).translated({0, 0.025 - 0.5 * p.t, 0});
  const std::string stl = dir + "/blind.stl";
  writeStl(stl, extractSurface(rasterise(blind, lat)));
  const Evaluation e = FilmCoolingEvaluator(o).evaluate(stl, dir + "/case", 0);
  EXPECT_FALSE(e.ok());
  EXPECT_NE(e.reason.find("does not cross the plate"), std::string::npos) << e.reason;
}

}  // namespace
}  // namespace lm
