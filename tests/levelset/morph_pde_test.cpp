// The PDE morph engine (narrow-band HJ-WENO5 / TVD-RK3) against analytic solutions.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "../../src/levelset/hj_weno.h"
#include "morph_pde_cases.h"

namespace lm {
namespace {

using namespace pdetest;

TEST(MorphPde, Weno5IsFifthOrderOnSmoothData) {
  // D- and D+ of sin at x = 0.3 from samples at spacing h: the error of WENO5 on smooth data is O(h^5)
  // (the nonlinear weights approach the optimal ones); float arithmetic limits it to ~1e-6.
  for (double h : {0.1, 0.05}) {
    const double x = 0.3;
    auto v = [&](int k) {
      return float((std::sin(x + (k + 1) * h) - std::sin(x + k * h)) / h);
    };  // (f_{k+1} - f_k) / h
    const float dm = detail::weno5(v(-3), v(-2), v(-1), v(0), v(1));
    const float dp = detail::weno5(v(2), v(1), v(0), v(-1), v(-2));
    EXPECT_NEAR(dm, std::cos(x), 4 * std::pow(h, 5) + 2e-6) << "h=" << h;
    EXPECT_NEAR(dp, std::cos(x), 4 * std::pow(h, 5) + 2e-6) << "h=" << h;
  }
  // Across a kink (|x| at 0) the weights pick the smooth side: D- = -1 and D+ = +1 at the kink's apex.
  EXPECT_NEAR(detail::weno5(-1.0f, -1.0f, -1.0f, 1.0f, 1.0f), -1.0f, 1e-3);
  EXPECT_NEAR(detail::weno5(1.0f, 1.0f, 1.0f, -1.0f, -1.0f), 1.0f, 1e-3);
}

TEST(MorphPde, GodunovPicksTheUpwindSide) {
  // F > 0: information comes from behind the moving front, i.e. from D- where it is positive, D+
  // where it is negative; a minimum (D- < 0 < D+) has zero gradient, a maximum takes the larger side.
  EXPECT_EQ(detail::godunovSq(1.0f, 1.0f, true), 1.0f);
  EXPECT_EQ(detail::godunovSq(-1.0f, 2.0f, true), 0.0f);
  EXPECT_EQ(detail::godunovSq(1.0f, -2.0f, true), 4.0f);
  // F < 0: mirrored.
  EXPECT_EQ(detail::godunovSq(-1.0f, -1.0f, false), 1.0f);
  EXPECT_EQ(detail::godunovSq(-1.0f, 2.0f, false), 4.0f);
  EXPECT_EQ(detail::godunovSq(1.0f, -2.0f, false), 0.0f);
  // The engine's branch-free form agrees everywhere.
  for (float dm : {-2.0f, -0.5f, 0.0f, 0.5f, 2.0f})
    for (float dp : {-2.0f, -0.5f, 0.0f, 0.5f, 2.0f})
      for (bool positive : {true, false}) {
        const float u = detail::godunovUpwind(dm, dp, positive ? 1.0f : -1.0f);
        EXPECT_EQ(u * u, detail::godunovSq(dm, dp, positive)) << dm << " " << dp << " " << positive;
      }
}

// Tolerances of the sphere tests: measured errors of the mean radius are 0.002-0.011 voxel for WENO5
// with RK3 or RK2 at N = 100 and N = 60 (t = 0.25 ... 2, 14 re-initialisations by t = 2), so the issue's
// 0.1 voxel bound holds with a wide margin; first order in space and time lags by ~0.2 voxel (numerical
// diffusion of the front's curvature). The spread (max - min crossing radius, i.e. loss of sphericity)
// measures 0.02-0.03 voxel; bound 0.5.
TEST(MorphPde, GrowingSphereWeno5Rk3) {
  // F = -f_B = R - r: dr/dt = R - r, r(t) = R - (R - r0) e^{-t}.
  double spread = 0;
  const double err = sphereError(0.25, 0.45, 100, PdeOptions{}, "weno5/rk3 grow", &spread);
  EXPECT_LT(err, 0.1);
  EXPECT_LT(spread, 0.5);
}

TEST(MorphPde, ShrinkingSphereWeno5Rk3) {
  double spread = 0;
  const double err = sphereError(0.45, 0.25, 100, PdeOptions{}, "weno5/rk3 shrink", &spread);
  EXPECT_LT(err, 0.1);
  EXPECT_LT(spread, 0.5);
}

TEST(MorphPde, GrowingSphereFirstOrderEuler) {
  PdeOptions opt;
  opt.space = SpatialScheme::FirstOrder;
  opt.time = TimeScheme::Euler;
  const double err = sphereError(0.25, 0.45, 60, opt, "first/euler grow N=60");
  // First order in space and time: measured 0.2 voxel at N=100; bound 0.5 voxel.
  EXPECT_LT(err, 0.5);
}

TEST(MorphPde, ShrinkingSphereRk2) {
  PdeOptions opt;
  opt.time = TimeScheme::Rk2;
  const double err = sphereError(0.45, 0.25, 60, opt, "weno5/rk2 shrink N=60");
  EXPECT_LT(err, 0.1);
}

// Largest move (voxels) of the zero crossings along the lattice edges between two grids on the same
// lattice; 1e9 if a crossing appeared or vanished.
double maxShift(const SdfGrid& a, const SdfGrid& b, size_t* compared) {
  double worst = 0;
  size_t n = 0;
  const Coord d = a.voxelDims();
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i < d.i; ++i) {
        const Coord c{i, j, k};
        for (int ax = 0; ax < 3; ++ax) {
          Coord m = c;
          m[ax] += 1;
          if (m[ax] >= d[ax]) continue;
          const float a0 = a.value(c), a1 = a.value(m), b0 = b.value(c), b1 = b.value(m);
          const bool ca = (a0 < 0) != (a1 < 0), cb = (b0 < 0) != (b1 < 0);
          if (ca != cb) return 1e9;
          if (!ca) continue;
          const double ta = double(a0) / (double(a0) - double(a1)), tb = double(b0) / (double(b0) - double(b1));
          worst = std::max(worst, std::fabs(ta - tb));
          ++n;
        }
      }
  *compared = n;
  return worst;
}

TEST(MorphPde, MorphingAShapeIntoItselfLeavesItUnchanged) {
  // F = -f_B = -phi: phi_t = phi |grad phi| keeps the zero set where it is (values only steepen, and
  // re-initialisation flattens them again).
  const Solid torus = Solid::torus(0.3, 0.12).rotatedDeg({30, 10, 0});
  Case c(torus, torus, 60);
  detail::PdeMorpher m(c.phi, *c.target, PdeOptions{});
  const double d0 = m.frontDistanceVoxels();
  m.advance(3.0, 0.0, 1000);
  size_t n = 0;
  const double shift = maxShift(c.phi, m.phi(), &n);
  std::printf("[self torus] steps=%d front distance %.4f -> %.4f vox, max crossing shift %.4f vox over %zu\n",
              m.steps(), d0, m.frontDistanceVoxels(), shift, n);
  EXPECT_GT(n, 1000u);
  // Tolerance: measured 0.03 voxel (along lattice edges) after 12 re-initialisations, which account for
  // all of it; bound 0.1 voxel.
  EXPECT_LT(shift, 0.1);
  EXPECT_LT(m.frontDistanceVoxels(), 0.1);
}

TEST(MorphPde, MorphingACubeIntoItselfStaysWithinTheTolerance) {
  // Sharp edges: each re-initialisation rounds them a little (12 re-initialisations alone move the edge
  // crossings by ~0.7 voxel); the morph speed pulls the front back to S_B, so it stays well within the
  // convergence tolerance (measured 0.21 voxel).
  const Solid cube = Solid::cube(0.6).rotatedDeg({20, 30, 0});
  Case c(cube, cube, 60);
  detail::PdeMorpher m(c.phi, *c.target, PdeOptions{});
  EXPECT_LT(m.frontDistanceVoxels(), 1e-3);
  EXPECT_EQ(m.advance(3.0, 0.5, 1000), 0.0) << "already converged: no step";
  m.advance(3.0, 0.0, 1000);
  std::printf("[self cube] steps=%d front distance %.4f vox\n", m.steps(), m.frontDistanceVoxels());
  EXPECT_LT(m.frontDistanceVoxels(), 0.35);
}

TEST(MorphPde, SphereToCubeConvergesAtN60) {
  Case c(Solid::sphere(0.5), Solid::cube(0.8), 60);
  detail::PdeMorpher m(c.phi, *c.target, PdeOptions{});
  const double t = m.advance(1e9, 0.5, 2000);
  std::printf("[sphere->cube N=60] steps=%d t=%.3f front distance %.3f vox\n", m.steps(), t, m.frontDistanceVoxels());
  EXPECT_LE(m.frontDistanceVoxels(), 0.5);
  EXPECT_LT(m.steps(), 2000);
  // The slowest point, the cube's corner ~ (0.4 sqrt 3 - 0.5) away, approaches at rate 1:
  // t ~ ln(distance / 0.5 h) plus the rounding of the corner; a finite time.
  EXPECT_LT(t, std::log((0.4 * std::sqrt(3.0) - 0.5) / (0.5 / 60)) + 3);
}

TEST(MorphPde, SameBytesWithOneOrTwoThreads) {
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    Case c(Solid::sphere(0.45), Solid::cube(0.7).rotatedDeg({10, 20, 30}), 48);
    detail::PdeMorpher m(c.phi, *c.target, PdeOptions{});
    m.advance(1.5, 0.0, 1000);
    return m.phi();
  };
  const int saved = omp_get_max_threads();
  const SdfGrid a = run(1), b = run(2);
  omp_set_num_threads(saved);
  ASSERT_EQ(a.leafCount(), b.leafCount());
  for (size_t s = 0; s < a.leafCount(); ++s) {
    ASSERT_EQ(a.leafLinear(int32_t(s)), b.leafLinear(int32_t(s)));
    ASSERT_EQ(std::memcmp(a.leaf(int32_t(s)).v, b.leaf(int32_t(s)).v, sizeof(Block)), 0) << "leaf " << s;
  }
  for (size_t l = 0; l < a.blockCount(); ++l) ASSERT_EQ(a.slotLinear(int64_t(l)), b.slotLinear(int64_t(l)));
}

TEST(MorphPde, RegionRestrictsTheMotion) {
  // Region: the half x > 0. The sphere grows there and stays put elsewhere.
  const double r0 = 0.25, R = 0.42;
  Case c(Solid::sphere(r0), Solid::sphere(R), 60);
  SdfGrid region = c.lattice;
  rasteriseSolid(Solid::box({1.0, 2.0, 2.0}).translated({0.5, 0, 0}), region);
  detail::PdeMorpher m(c.phi, *c.target, PdeOptions{}, &region);
  const double t = 1.0;
  m.advance(t, 0.0, 1000);
  const double h = c.lattice.voxelSize();
  // How far the front moved from S_A (voxels), beyond 3 voxels from the region's wall.
  double moved = 0;
  size_t n = 0;
  for (const Vec3& p : crossings(m.phi()))
    if (p.x < -3 * h) {
      moved = std::max(moved, std::fabs(length(p) - r0) / h);
      ++n;
    }
  double grown = 0;
  size_t k = 0;
  for (const Vec3& p : crossings(m.phi()))
    if (p.x > 0 && std::fabs(p.y) < 0.5 * p.x && std::fabs(p.z) < 0.5 * p.x) {  // a cone around +x
      grown += length(p);
      ++k;
    }
  grown /= double(k);
  const double expect = R - (R - r0) * std::exp(-t);
  std::printf("[region] steps=%d front outside moved %.4f vox (%zu crossings); radius inside %.4f expect %.4f\n",
              m.steps(), moved, n, grown, expect);
  EXPECT_GT(n, 500u);
  // Outside the region F = 0 exactly: only the 14 re-initialisations touch the front there (each moves
  // a smooth front by < 0.05 voxel, here by less than 0.01 on average); bound 0.1 voxel.
  EXPECT_LT(moved, 0.1);
  // Inside, away from the region's wall, the front follows the unrestricted solution.
  EXPECT_NEAR(grown, expect, 0.25 * h);
  // The front distance counts only where the front may move, so a restricted morph can converge.
  EXPECT_LT(m.frontDistanceVoxels(), (R - r0) / h);
}

}  // namespace
}  // namespace lm
