// Re-initialisation (eq. 5): |grad phi| = 1 restored, zero level set kept in place.
#include "levelmorph/reinitialise.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>

#include "test_support.h"

namespace lm {
namespace {

// Zero crossings of phi along x-edges of the lattice, keyed by the edge's lower sample, in voxels.
std::map<std::tuple<int, int, int>, double> crossings(const SdfGrid& g) {
  std::map<std::tuple<int, int, int>, double> out;
  const Coord d = g.voxelDims();
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i + 1 < d.i; ++i) {
        const float a = g.value({i, j, k}), b = g.value({i + 1, j, k});
        if ((a < 0) != (b < 0)) out[{i, j, k}] = i + double(a) / (double(a) - double(b));
      }
  return out;
}

double maxShift(const SdfGrid& before, const SdfGrid& after) {
  auto a = crossings(before), b = crossings(after);
  EXPECT_EQ(a.size(), b.size()) << "the interface changed topology";
  double worst = 0;
  for (auto& [key, x] : a) {
    auto it = b.find(key);
    if (it == b.end()) return 1e9;
    worst = std::max(worst, std::fabs(it->second - x));
  }
  return worst;
}

const BBox kUnit{{-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}};

TEST(Reinitialise, ExactSphereStaysPut) {
  const double h = 0.01, r = 0.37;
  auto f = [&](const Vec3& p) { return length(p) - r; };
  SdfGrid g = test::analyticGrid(f, kUnit, h);
  SdfGrid before = g;
  reinitialise(g);
  // The bound: the zero level set moves by less than 0.05 voxel on smooth shapes.
  EXPECT_LT(maxShift(before, g), 0.05);
}

TEST(Reinitialise, SteepDistortedFieldBecomesADistance) {
  const double h = 0.01, r = 0.37;
  // Same zero set as the sphere, but |grad phi| between 1.5 and 3.5: what a morph step leaves behind.
  auto f = [&](const Vec3& p) { return (length(p) - r) * (2.5 + std::sin(7 * p.x) * std::cos(5 * p.y)); };
  SdfGrid g = test::analyticGrid(f, kUnit, h, kDefaultBandwidth, 3.5);
  SdfGrid before = g;
  reinitialise(g);
  EXPECT_LT(maxShift(before, g), 0.05);
  // Values are a distance again: first-order upwind error on a sphere of 37 voxels stays under 0.1 voxel
  // in the 3-voxel band (measured ~0.03).
  double worst = 0;
  for (size_t s = 0; s < g.leafCount(); ++s) {
    const Coord b = g.leafBlock(int32_t(s));
    for (int n = 0; n < kBlockVoxels; ++n) {
      const Coord c{b.i * 8 + (n & 7), b.j * 8 + ((n >> 3) & 7), b.k * 8 + (n >> 6)};
      const double exact = length(g.worldOf(c)) - r;
      if (std::fabs(exact) < g.background() - h) worst = std::max(worst, std::fabs(g.value(c) - exact) / h);
    }
  }
  EXPECT_LT(worst, 0.1);
  std::printf("worst distance error after reinit: %.4f voxel\n", worst);
}

TEST(Reinitialise, PlaneIsExact) {
  const double h = 0.01;
  const Vec3 n = normalize(Vec3{1, 2, 3});
  auto f = [&](const Vec3& p) { return 3.0 * (dot(p, n) - 0.0123); };
  SdfGrid g = test::analyticGrid(f, kUnit, h, kDefaultBandwidth, 3.0);
  reinitialise(g);
  double worst = 0;
  for (size_t s = 0; s < g.leafCount(); ++s) {
    const Coord b = g.leafBlock(int32_t(s));
    for (int n2 = 0; n2 < kBlockVoxels; ++n2) {
      const Coord c{b.i * 8 + (n2 & 7), b.j * 8 + ((n2 >> 3) & 7), b.k * 8 + (n2 >> 6)};
      const double exact = dot(g.worldOf(c), n) - 0.0123;
      // The plane runs into the domain's edge, where upwind information would come from outside:
      // judge only samples a band-width away from the edge.
      const Coord d = g.voxelDims();
      bool nearEdge = false;
      for (int a = 0; a < 3; ++a) nearEdge |= c[a] < 4 || c[a] >= d[a] - 4;
      if (!nearEdge && std::fabs(exact) < g.background() - h)
        worst = std::max(worst, std::fabs(g.value(c) - exact) / h);
    }
  }
  // Interface values are exact for a plane (central differences of a linear function) and the
  // Godunov update is exact for linear data, so only float rounding remains.
  EXPECT_LT(worst, 1e-4);
}

TEST(Reinitialise, SameResultWithOneOrTwoThreads) {
  auto f = [&](const Vec3& p) { return 2 * (length(p - Vec3{0.05, 0, 0}) - 0.3); };
  SdfGrid a = test::analyticGrid(f, kUnit, 0.02, kDefaultBandwidth, 2.0), b = a;
  omp_set_num_threads(1);
  reinitialise(a);
  omp_set_num_threads(2);
  reinitialise(b);
  ASSERT_EQ(a.leafCount(), b.leafCount());
  for (size_t s = 0; s < a.leafCount(); ++s)
    ASSERT_EQ(0, std::memcmp(a.leaf(int32_t(s)).v, b.leaf(int32_t(s)).v, sizeof(Block)));
}

}  // namespace
}  // namespace lm
