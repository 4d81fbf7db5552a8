// Mesh rasterisation: exact band distance and robust inside/outside.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <random>

#include "../../src/levelset/triangle_distance.h"
#include "../../src/levelset/winding.h"
#include "levelmorph/rasterise.h"
#include "test_support.h"

namespace lm {
namespace {

double bruteDistance(const TriMesh& m, const Vec3& p) {
  double best = 1e300;
  for (const auto& t : m.triangles)
    best = std::min(best, detail::pointTriangleDistance2(p, m.vertices[size_t(t[0])], m.vertices[size_t(t[1])],
                                                         m.vertices[size_t(t[2])]));
  return std::sqrt(best);
}

// Largest gap between an inscribed tessellated sphere and the true sphere (its Hausdorff distance).
double tessellationError(const TriMesh& m, const Vec3& c, double r) { return r - bruteDistance(m, c); }

double boxDistance(const Vec3& p, const Vec3& half) {
  Vec3 q = vabs(p) - half;
  return length(vmax(q, Vec3{})) + std::min(std::max({q.x, q.y, q.z}), 0.0);
}

template <class F>
void forEachSample(const SdfGrid& g, F f) {
  const Coord d = g.voxelDims();
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i < d.i; ++i) f(Coord{i, j, k});
}

TEST(RasteriseMesh, TessellatedSphereMatchesAnalyticAtN100) {
  const double r = 0.5;
  const TriMesh m = test::uvSphere(r, {0, 0, 0}, 21000);
  ASSERT_GE(m.triangleCount(), 20000u);
  const double tess = tessellationError(m, {0, 0, 0}, r);
  SdfGrid g = rasterise(m, LatticeOptions{});
  const double h = g.voxelSize();
  EXPECT_NEAR(h, 0.01, 1e-12);  // N = 100 across the unit box
  // Tolerance: the bound, tessellation (Hausdorff) error plus 0.01 h. Inside the band the
  // signed distances to two surfaces differ by at most their Hausdorff distance.
  double worst = 0;
  size_t inBand = 0;
  forEachSample(g, [&](const Coord& c) {
    const double exact = length(g.worldOf(c)) - r;
    const float v = g.value(c);
    if (std::fabs(exact) < g.background() - tess - 0.01 * h) {
      worst = std::max(worst, std::fabs(v - exact));
      ++inBand;
    } else {
      ASSERT_EQ(v < 0, exact < 0) << "sign wrong far from the surface";
    }
  });
  EXPECT_GT(inBand, 100000u);
  EXPECT_LE(worst, tess + 0.01 * h) << "tessellation error " << tess;
}

TEST(RasteriseMesh, BandDistanceEqualsBruteForce) {
  const TriMesh m = test::uvSphere(0.4, {0.013, -0.021, 0.007}, 2000);
  SdfGrid g = rasterise(m, LatticeOptions{.voxel = 0, .resolution = 40});
  std::mt19937 rng(7);
  size_t checked = 0;
  for (size_t s = 0; s < g.leafCount(); s += 3) {
    const Coord b = g.leafBlock(int32_t(s));
    for (int n = 0; n < kBlockVoxels; n += 17) {
      const Coord c{b.i * 8 + (n & 7), b.j * 8 + ((n >> 3) & 7), b.k * 8 + (n >> 6)};
      const double ref = std::min(bruteDistance(m, g.worldOf(c)), double(g.background()));
      // Tolerance: float32 storage of values below 0.05 world units, ~4e-9; allow 1e-6 h.
      ASSERT_NEAR(std::fabs(g.value(c)), ref, 1e-6 * g.voxelSize()) << c.i << "," << c.j << "," << c.k;
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000u);
}

TEST(RasteriseMesh, TwelveTriangleCubeIsExact) {
  const TriMesh m = test::boxMesh({-0.4, -0.4, -0.4}, {0.4, 0.4, 0.4});
  SdfGrid g = rasterise(m, LatticeOptions{});
  const double h = g.voxelSize();
  forEachSample(g, [&](const Coord& c) {
    const double exact =
        std::clamp(boxDistance(g.worldOf(c), {0.4, 0.4, 0.4}), -double(g.background()), double(g.background()));
    // Tolerance: 1e-4 h, the bound for exact distances (float storage is far below it).
    ASSERT_NEAR(g.value(c), exact, 1e-4 * h);
  });
}

// Compares inside/outside of every sample against the analytic sphere away from the surface.
void expectSphereSigns(const SdfGrid& g, double r, double margin) {
  size_t wrong = 0;
  forEachSample(g, [&](const Coord& c) {
    const double exact = length(g.worldOf(c)) - r;
    if (std::fabs(exact) > margin && (g.value(c) < 0) != (exact < 0)) ++wrong;
  });
  EXPECT_EQ(wrong, 0u);
}

TEST(RasteriseMesh, SphereWithOneTriangleRemovedKeepsItsInside) {
  TriMesh m = test::uvSphere(0.5, {0, 0, 0}, 5000);
  const double tess = tessellationError(m, {0, 0, 0}, 0.5);
  m.triangles.erase(m.triangles.begin() + long(m.triangles.size() / 2));  // a hole on the equator
  SdfGrid g = rasterise(m, LatticeOptions{.voxel = 0, .resolution = 60});
  // Margin: the tessellation error; the hole itself is bridged by the winding number.
  expectSphereSigns(g, 0.5, tess + 1e-9);
}

TEST(RasteriseMesh, FlippedDuplicatedAndDegenerateTrianglesAreMended) {
  TriMesh m = test::uvSphere(0.5, {0, 0, 0}, 5000);
  const double tess = tessellationError(m, {0, 0, 0}, 0.5);
  std::mt19937 rng(3);
  for (auto& t : m.triangles)
    if (rng() % 10 == 0) std::swap(t[1], t[2]);
  m.triangles.push_back(m.triangles[17]);  // duplicate
  m.triangles.push_back({5, 5, 9});        // degenerate
  SdfGrid g = rasterise(m, LatticeOptions{.voxel = 0, .resolution = 60});
  expectSphereSigns(g, 0.5, tess + 1e-9);
}

TEST(RasteriseMesh, WhollyInvertedShellIsStillSolid) {
  TriMesh m = test::uvSphere(0.5, {0, 0, 0}, 3000);
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  SdfGrid g = rasterise(m, LatticeOptions{.voxel = 0, .resolution = 50});
  expectSphereSigns(g, 0.5, tessellationError(m, {0, 0, 0}, 0.5) + 1e-9);
}

TEST(RasteriseMesh, TwoOverlappingShellsGiveTheUnion) {
  TriMesh m = test::uvSphere(0.4, {-0.2, 0, 0}, 4000);
  m.append(test::uvSphere(0.4, {0.2, 0, 0}, 4000));
  const double tess = tessellationError(test::uvSphere(0.4, {0, 0, 0}, 4000), {0, 0, 0}, 0.4);
  SdfGrid g = rasterise(m, LatticeOptions{.voxel = 0, .resolution = 60});
  size_t wrong = 0;
  forEachSample(g, [&](const Coord& c) {
    const Vec3 p = g.worldOf(c);
    const double exact = std::min(length(p - Vec3{-0.2, 0, 0}), length(p - Vec3{0.2, 0, 0})) - 0.4;
    if (std::fabs(exact) > tess + 1e-9 && (g.value(c) < 0) != (exact < 0)) ++wrong;
  });
  EXPECT_EQ(wrong, 0u);
  // The shared region is inside, not cancelled as it would be under an even-odd rule.
  EXPECT_LT(g.value(g.voxelDims().i / 2 == 0 ? Coord{}
                                             : Coord{g.voxelDims().i / 2, g.voxelDims().j / 2, g.voxelDims().k / 2}),
            0);
}

TEST(RasteriseMesh, SameResultWithOneOrTwoThreads) {
  const TriMesh m = test::uvSphere(0.5, {0.01, 0.02, 0.03}, 8000);
  omp_set_num_threads(1);
  SdfGrid a = rasterise(m, LatticeOptions{.voxel = 0, .resolution = 50});
  omp_set_num_threads(2);
  SdfGrid b = rasterise(m, LatticeOptions{.voxel = 0, .resolution = 50});
  ASSERT_EQ(a.leafCount(), b.leafCount());
  for (size_t s = 0; s < a.leafCount(); ++s) {
    ASSERT_EQ(a.leafLinear(int32_t(s)), b.leafLinear(int32_t(s)));
    ASSERT_EQ(0, std::memcmp(a.leaf(int32_t(s)).v, b.leaf(int32_t(s)).v, sizeof(Block)));
  }
  EXPECT_EQ(a.insideTileCount(), b.insideTileCount());
}

}  // namespace
}  // namespace lm

namespace lm {
namespace {

// An open tube (no caps): lines along its axis see no crossings, so only the winding number decides.
TriMesh openTube(double r, double len, int n) {
  TriMesh m;
  for (int s = 0; s < n; ++s) {
    double a = 2 * M_PI * s / n;
    m.vertices.push_back({r * std::cos(a), r * std::sin(a), -len / 2});
    m.vertices.push_back({r * std::cos(a), r * std::sin(a), len / 2});
  }
  for (int s = 0; s < n; ++s) {
    int a0 = 2 * s, a1 = 2 * s + 1, b0 = 2 * ((s + 1) % n), b1 = b0 + 1;
    m.triangles.push_back({a0, b0, b1});
    m.triangles.push_back({a0, b1, a1});
  }
  return m;
}

TEST(RasteriseMesh, OpenSurfaceFollowsTheGeneralisedWindingNumber) {
  const TriMesh m = openTube(0.3, 1.0, 48);
  SdfGrid g = rasterise(m, LatticeOptions{.voxel = 0, .resolution = 40});
  const Coord mid{g.voxelDims().i / 2, g.voxelDims().j / 2, g.voxelDims().k / 2};
  EXPECT_LT(g.value(mid), 0) << "the middle of a long open tube has winding number near 1";
  size_t checked = 0, wrong = 0;
  for (size_t s = 0; s < g.leafCount(); ++s) {
    const Coord b = g.leafBlock(int32_t(s));
    for (int n = 0; n < kBlockVoxels; n += 5) {
      const Coord c{b.i * 8 + (n & 7), b.j * 8 + ((n >> 3) & 7), b.k * 8 + (n >> 6)};
      const double w = detail::generalisedWinding(m, g.worldOf(c));
      if (std::fabs(std::fabs(w) - 0.5) < 0.05 || std::fabs(g.value(c)) < 1e-7) continue;  // ambiguous by definition
      ++checked;
      if ((g.value(c) < 0) != (std::fabs(w) >= 0.5)) ++wrong;
    }
  }
  EXPECT_GT(checked, 1000u);
  EXPECT_EQ(wrong, 0u);
}

}  // namespace
}  // namespace lm
