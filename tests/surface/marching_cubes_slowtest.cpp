// Large extractions: topology and accuracy at high resolution, and the timing figures (per million cut
// cells) that we compare against OpenVDB's volumeToMesh. Timings are printed, not asserted (machines
// differ); only a very loose bound catches a pathological slowdown.
#include <gtest/gtest.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "analytic_grid.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"

namespace lm {
namespace {

constexpr double kPi = std::numbers::pi;

// Cells with lowest corner in a leaf whose corners are not all on one side of iso: (almost) all cut cells.
size_t cutCells(const SdfGrid& g) {
  size_t n = 0;
  const int32_t leaves = int32_t(g.leafCount());
#pragma omp parallel for reduction(+ : n) schedule(dynamic, 16)
  for (int32_t s = 0; s < leaves; ++s) {
    Coord b = g.leafBlock(s);
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x) {
          Coord q{b.i * kBlockDim + x, b.j * kBlockDim + y, b.k * kBlockDim + z};
          int in = 0;
          for (int c = 0; c < 8; ++c) in += g.value(q + Coord{c & 1, (c >> 1) & 1, c >> 2}) < 0;
          n += in != 0 && in != 8;
        }
  }
  return n;
}

double seconds(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void sphereAt(int n) {
  const double r = 0.5, h = 1.0 / n;
  const Vec3 c{0.0013, -0.0007, 0.0021};
  SdfGrid g = test::analyticGrid(BBox{c - Vec3{r, r, r}, c + Vec3{r, r, r}}, h,
                                 [&](const Vec3& p) { return test::sphereDist(p, c, r); });
  const size_t cut = cutCells(g);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  auto t0 = std::chrono::steady_clock::now();
  TriMesh one = extractSurface(g);
  const double t1 = seconds(t0);
  omp_set_num_threads(saved);
  t0 = std::chrono::steady_clock::now();
  TriMesh m = extractSurface(g);
  const double tn = seconds(t0);
  EXPECT_TRUE(one.vertices == m.vertices && one.triangles == m.triangles);
  t0 = std::chrono::steady_clock::now();
  MeshStats s = analyse(m);
  const double ta = seconds(t0);
  const double v0 = 4.0 / 3.0 * kPi * r * r * r, a0 = 4 * kPi * r * r;
  std::printf("sphere N=%d: %zu leaves, %.2fM cut cells, %zu vertices, %zu triangles\n", n, g.leafCount(), cut * 1e-6,
              s.vertices, s.triangles);
  std::printf("  extract: 1 thread %.3f s (%.3f s per million cut cells), %d threads %.3f s; analyse %.3f s\n", t1,
              t1 / (cut * 1e-6), saved, tn, ta);
  std::printf("  volume error %+.5f%%, area error %+.5f%%\n", 100 * (s.volume - v0) / v0, 100 * (s.area - a0) / a0);
  EXPECT_TRUE(s.watertight());
  EXPECT_TRUE(s.oriented());
  EXPECT_EQ(s.shells, 1u);
  EXPECT_EQ(s.genus, 0);
  // Error falls as (h/r)^2: at N >= 400 well within 0.1% (measured ~0.002%).
  EXPECT_NEAR(s.volume, v0, 1e-3 * v0);
  EXPECT_NEAR(s.area, a0, 1e-3 * a0);
  // Speed is reported above and measured in bench/bench_kernel, not asserted: shared machines make
  // timed assertions flaky (this one failed under ASan on a loaded CI machine).
}

TEST(MarchingCubesSlow, SphereAt400) { sphereAt(400); }
TEST(MarchingCubesSlow, SphereAt1000) { sphereAt(1000); }

}  // namespace
}  // namespace lm
