// The PDE morph engine at the paper's resolution and finer (slow: seconds each).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "morph_pde_cases.h"

namespace lm {
namespace {

using namespace pdetest;

TEST(MorphPdeSlow, GrowingSphereWeno5Rk3AtN200) {
  // Same bound as at N = 100 (0.1 voxel); measured errors are a few hundredths of a voxel.
  double spread = 0;
  const double err = sphereError(0.25, 0.45, 200, PdeOptions{}, "weno5/rk3 grow N=200", &spread);
  EXPECT_LT(err, 0.1);
  EXPECT_LT(spread, 0.5);
}

TEST(MorphPdeSlow, FirstOrderAtN100) {
  PdeOptions opt;
  opt.space = SpatialScheme::FirstOrder;
  const double err = sphereError(0.45, 0.25, 100, opt, "first/rk3 shrink N=100");
  // Measured 0.07 voxel (first order in space; 0.2 voxel with Euler in time too); bound 0.5 voxel.
  EXPECT_LT(err, 0.5);
}

TEST(MorphPdeSlow, SphereToCubeConvergesAtN100) {
  // The acceptance case on the paper's lattice: front within 0.5 voxel of the cube.
  Case c(Solid::sphere(0.5), Solid::cube(0.8), 100);
  detail::PdeMorpher m(c.phi, *c.target, PdeOptions{});
  const double t = m.advance(1e9, 0.5, 2000);
  std::printf("[sphere->cube N=100] steps=%d t=%.3f front distance %.3f vox\n", m.steps(), t, m.frontDistanceVoxels());
  EXPECT_LE(m.frontDistanceVoxels(), 0.5);
  // The slowest point (the cube's corner, 0.19 away) approaches at rate 1: t ~ ln(0.19 / 0.005) = 3.6, plus
  // the rounded corner's slower final approach; measured t = 5.0 in 63 steps.
  EXPECT_LT(m.steps(), 150);
  EXPECT_LT(t, 10.0);
}

}  // namespace
}  // namespace lm
