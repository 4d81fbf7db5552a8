// Film-cooling accuracy checks (label "slow"; each case is the coarse preset, ~150k cells and a few minutes
// serial, but for the mesh levels' medium and fine ones, 30 and 60+ min): the round 35-degree hole against the
// published band of its effectiveness, discharge coefficient and lift-off, the table 2 operating point, three mesh
// levels, the three parents' mass flows, and a decomposed run against a serial one. Reference facts:
// /work/shared/reference/validation.md
// ("Film cooling"); docs/FLOW.md has the measured table.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "levelmorph/film_cooling.h"
#include "levelmorph/grid_convergence.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/rasterise.h"
#include "test_support.h"

namespace lm {
namespace {

struct CaseRun {
  Evaluation e;
  std::vector<double> x, lateral, centreline;  // eta_profile.csv
  double d(const char* k) const { return e.diagnostics.count(k) ? e.diagnostics.at(k) : NAN; }
  // Laterally averaged eta over x/D in [a, b].
  double lateralMean(double a, double b) const {
    double s = 0;
    int n = 0;
    for (size_t i = 0; i < x.size(); ++i)
      if (x[i] >= a && x[i] <= b) s += lateral[i], ++n;
    return n ? s / n : NAN;
  }
};

CaseRun run(const std::string& tag, const std::string& shape, FilmCoolingOptions o) {
  const std::string dir = test::tempDir(tag);
  LatticeOptions lat;
  lat.voxel = o.geometry.diameter / 32;
  writeStl(dir + "/hole.stl", extractSurface(rasterise(filmCoolingHole(o.geometry, shape), lat)));
  CaseRun r;
  r.e = runFilmCoolingCase(dir + "/hole.stl", dir + "/case", o);
  std::ifstream csv(dir + "/case/eta_profile.csv");
  std::string line;
  std::getline(csv, line);
  while (std::getline(csv, line)) {
    double a, b, c;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf", &a, &b, &c) == 3) {
      r.x.push_back(a);
      r.lateral.push_back(b);
      r.centreline.push_back(c);
    }
  }
  std::printf(
      "[%s] %s: eta %.4f mdot %.4g kg/s M %.3f DR %.3f I %.3f Cd %.3f Re %.0f cells %.0f it %.0f "
      "eta [%.4f, %.4f] imbalance mass %.2g energy %.2g, %.0f s%s\n",
      tag.c_str(), r.e.ok() ? "done" : r.e.reason.c_str(), r.e.objectives.count("eta") ? r.e.objectives.at("eta") : NAN,
      r.e.objectives.count("mdot") ? r.e.objectives.at("mdot") : NAN, r.d("blowing_ratio"), r.d("density_ratio"),
      r.d("momentum_flux_ratio"), r.d("discharge_coefficient"), r.d("reynolds"), r.d("cells"), r.d("iterations"),
      r.d("eta_min"), r.d("eta_max"), r.d("mass_imbalance"), r.d("energy_imbalance"), r.e.seconds,
      r.e.note.empty() ? "" : ("; " + r.e.note).c_str());
  return r;
}

// Every converged case: an adiabatic wall's eta within -0.01..1.01 (the wall sits at the recovery
// temperature, eta uses total temperatures) and the balance bounds. The solver's walls sit lower
// than that: rhoSimpleFoam has no viscous work and diffuses static enthalpy (the plate upstream of the hole
// recovers 0.18-0.27 of its dynamic temperature, not 0.89), so under the fast lifted jet (M 2) five faces
// past the trailing edge read up to 1.0138 and this bound fails there as measured (2026-12-25; docs/FLOW.md,
// "The adiabatic wall's temperature and the eta bound").
void expectPhysical(const CaseRun& r) {
  ASSERT_TRUE(r.e.ok()) << r.e.reason;
  EXPECT_EQ(r.d("converged"), 1) << r.e.note;
  EXPECT_GE(r.d("eta_min"), -0.01);
  EXPECT_LE(r.d("eta_max"), 1.01);
  EXPECT_LT(r.d("mass_imbalance"), 0.005);
  EXPECT_LT(r.d("energy_imbalance"), 0.01);
}

TEST(FilmCoolingSlow, RoundHoleAtTable2Conditions) {
  // The seed's own operating point: the jet near lift-off, M about 1.3, DR about 2.3, I about 0.7.
  const CaseRun r = run("fc_table2", "circle", FilmCoolingOptions{});
  ASSERT_NO_FATAL_FAILURE(expectPhysical(r));
  EXPECT_NEAR(r.d("blowing_ratio"), 1.3, 0.3);
  EXPECT_NEAR(r.d("density_ratio"), 2.3, 0.1);
  EXPECT_NEAR(r.d("momentum_flux_ratio"), 0.7, 0.25);
  // Table 2's mainstream Re at the cross-flow inlet: the outlet's momentum balance assumes the coolant at a
  // discharge coefficient of 0.66; 0.55-0.85 would move Re by about 2 % (measured: 10 013 at C_D 0.70).
  EXPECT_NEAR(r.d("reynolds"), 1e4, 0.02e4);
  const double eta = r.e.objectives.at("eta");
  EXPECT_GE(eta, 0.08);  // the band for this point
  EXPECT_LE(eta, 0.25);
  // Short inclined round holes: 0.55-0.85 (Gritsch, Schulz & Wittig 1998; Hay & Lampard 1998).
  EXPECT_GE(r.d("discharge_coefficient"), 0.55);
  EXPECT_LE(r.d("discharge_coefficient"), 0.85);
}

TEST(FilmCoolingSlow, RoundHoleAttachedAndLiftedOff) {
  // M about 0.5, DR about 2 (table 2's temperatures): laterally averaged eta of a row of 35-degree round
  // holes at P/D 3 lies in 0.10-0.40 over 0 <= x/D <= 15, falls downstream, and the centreline is above
  // the lateral average (validation.md; RANS over-predicts the centreline, so the margin is generous).
  // The plenum pressure is corrected until M is within the evaluator's 3%.
  FilmCoolingOptions low;
  low.conditions.blowingRatio = 0.5;
  const CaseRun a = run("fc_m05", "circle", low);
  ASSERT_NO_FATAL_FAILURE(expectPhysical(a));
  EXPECT_NEAR(a.d("blowing_ratio"), 0.5, 0.03 * 0.5);
  const double eta = a.e.objectives.at("eta");
  EXPECT_GE(eta, 0.10);
  EXPECT_LE(eta, 0.40);
  EXPECT_GT(a.lateralMean(1, 4), a.lateralMean(6, 9));
  EXPECT_GT(a.lateralMean(6, 9), a.lateralMean(12, 15));
  for (size_t i = 0; i < a.x.size(); ++i) EXPECT_GE(a.centreline[i], a.lateral[i]) << "x/D " << a.x[i];

  // M about 2: the jet lifts off (I = M^2/DR about 1.8 > 0.8, Sinha et al. 1991) and eta near the hole
  // falls below the attached jet's.
  FilmCoolingOptions high;
  high.conditions.blowingRatio = 2.0;
  const CaseRun b = run("fc_m2", "circle", high);
  ASSERT_NO_FATAL_FAILURE(expectPhysical(b));
  EXPECT_NEAR(b.d("blowing_ratio"), 2.0, 0.03 * 2.0);
  EXPECT_LT(b.lateralMean(0, 5), a.lateralMean(0, 5));
}

TEST(FilmCoolingSlow, ThreeMeshLevelsAndTheirGci) {
  // The presets coarse, medium and fine (one refinement family: 4, 6 and 8 cells across D, the exit split
  // twice across the row on each). The checks: two mesh levels within 10 % (medium and fine), and
  // the coarse preset within 15 % of the fine one. Measured 2026-12-24: coarse 0.1580, medium 0.1777, fine
  // 0.1720 (151k, 532k, 1.27M cells): medium 3.3 % from fine, coarse 8.1 % under it; not monotone, so no
  // GCI (docs/FLOW.md, "Two splits across the row"). Without the split the levels read 0.1002, 0.1392,
  // 0.1483 (112k, 385k, 926k): coarse 32 % under fine, which failed.
  std::vector<CaseRun> runs;
  for (const char* level : {"coarse", "medium", "fine"}) {
    FilmCoolingOptions o;
    applyFilmCoolingPreset(o.mesh, level);
    // The fine level is about 60-80 min here serial (55 min of CPU solving, 2026-12-24); the limit guards against hangs
    // only (60 min of wall was not enough for the medium level beside two other solves, 2026-12-18).
    o.timeoutSeconds = 6 * 3600;
    runs.push_back(run(std::string("fc_mesh_") + level, "circle", o));
    ASSERT_NO_FATAL_FAILURE(expectPhysical(runs.back()));
  }
  const double e3 = runs[0].e.objectives.at("eta"), e2 = runs[1].e.objectives.at("eta"),
               e1 = runs[2].e.objectives.at("eta");
  const double r21 = refinementRatio(runs[2].d("cells"), runs[1].d("cells"));
  const double r32 = refinementRatio(runs[1].d("cells"), runs[0].d("cells"));
  const GridConvergence g = gridConvergence(e1, e2, e3, r21, r32);
  std::printf(
      "mesh levels: eta %.4f, %.4f, %.4f (%.0f, %.0f, %.0f cells); medium %+.1f%%, coarse %+.1f%% of fine; %s\n", e3,
      e2, e1, runs[0].d("cells"), runs[1].d("cells"), runs[2].d("cells"), 100 * (e2 - e1) / e1, 100 * (e3 - e1) / e1,
      g.ok ? ("p " + std::to_string(g.p) + ", extrapolated " + std::to_string(g.extrapolated) + ", GCI_fine " +
              std::to_string(100 * g.gciFine) + " %")
                 .c_str()
           : ("no GCI: " + g.note).c_str());
  EXPECT_GT(runs[1].d("cells"), 2 * runs[0].d("cells"));
  EXPECT_GT(runs[2].d("cells"), 2 * runs[1].d("cells"));
  EXPECT_NEAR(e2, e1, 0.10 * e1);  // two levels within 10 %
  EXPECT_NEAR(e3, e1, 0.15 * e1);  // the coarse preset's goal: within 15 % of the fine preset
}

TEST(FilmCoolingSlow, DecomposedRunMatchesSerial) {
  // Two MPI ranks (decomposePar hierarchical) against serial on the tiny mesh: both objectives agree within
  // the convergence tolerance (1% spread over the window), the only difference being the order of the
  // parallel sums and the iteration the run stopped at. Measured: eta 0.15304 / 0.15306, mdot 0.003% apart.
  FilmCoolingOptions serial;
  applyFilmCoolingPreset(serial.mesh, "tiny");
  FilmCoolingOptions parallel = serial;
  parallel.np = 2;
  const CaseRun a = run("fc_np1", "circle", serial);
  const CaseRun b = run("fc_np2", "circle", parallel);
  ASSERT_NO_FATAL_FAILURE(expectPhysical(a));
  ASSERT_NO_FATAL_FAILURE(expectPhysical(b));
  for (const char* k : {"eta", "mdot"})
    EXPECT_NEAR(a.e.objectives.at(k), b.e.objectives.at(k), serial.tolerance * a.e.objectives.at(k)) << k;
}

TEST(FilmCoolingSlow, ParentsPassDifferentMassFlows) {
  // Figure 18: the square, circle and triangle exits of equal area pass different mass flows at the same
  // pressures (the exit's shape changes its losses).
  std::vector<double> m;
  for (const auto& s : filmCoolingHoleShapes()) {
    const CaseRun r = run("fc_parent_" + s, s, FilmCoolingOptions{});
    ASSERT_NO_FATAL_FAILURE(expectPhysical(r));
    m.push_back(r.e.objectives.at("mdot"));
  }
  for (size_t i = 0; i < m.size(); ++i)
    for (size_t j = i + 1; j < m.size(); ++j) EXPECT_GT(std::fabs(m[i] - m[j]), 0.005 * m[i]) << i << " " << j;
}

}  // namespace
}  // namespace lm
