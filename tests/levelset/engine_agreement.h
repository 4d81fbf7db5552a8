// Shared by the fast and slow engine-agreement tests: run both engines at the same frame times and
// compare their shapes frame by frame.
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/morph.h"
#include "levelmorph/reinitialise.h"

namespace lm::test {

struct Frames {
  MorphResult result;
  std::vector<SdfGrid> grids;
  std::vector<FrameRecord> records;
  std::vector<double> areas;
};

inline Frames run(const Solid& a, const Solid& b, const MorphOptions& opt) {
  Frames f;
  f.result = morph(a, b, opt, [&](const SdfGrid& g, FrameRecord& r) {
    f.grids.push_back(g);
    f.records.push_back(r);
    f.areas.push_back(analyse(extractSurface(g)).area);
  });
  return f;
}

// Volume where one frame is inside and the other is not.
inline double disagreement(const SdfGrid& x, const SdfGrid& y) {
  const Coord d = x.voxelDims();
  size_t n = 0;
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i < d.i; ++i) n += (x.value({i, j, k}) < 0) != (y.value({i, j, k}) < 0);
  const double h = x.voxelSize();
  return double(n) * h * h * h;
}

// The largest separation of the two frames' surfaces, in voxels: over the samples where one frame is
// inside and the other is not (which lie between the two surfaces), the sum of their distances to the
// two surfaces, from re-initialised copies (the arrival frame's values are a distance to first order
// only). Where the mean separation averages an edge away, this sees it.
inline double maxSeparation(const SdfGrid& x, const SdfGrid& y) {
  SdfGrid rx = x, ry = y;
  reinitialise(rx);
  reinitialise(ry);
  const Coord d = x.voxelDims();
  double most = 0;
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i < d.i; ++i) {
        const float u = rx.value({i, j, k}), v = ry.value({i, j, k});
        if ((u < 0) != (v < 0)) most = std::max(most, double(std::fabs(u) + std::fabs(v)));
      }
  return most / x.voxelSize();
}

// The largest separation must stay under 1 voxel, twice the tolerance: near S_B each engine's front is
// within the tolerance (0.5 voxel) of it, possibly on opposite sides, and a sharp edge is where they part
// most: the PDE engine's re-initialised WENO5 front rounds an inclined edge off and comes no closer there
// than about 0.1 voxel, while the arrival engine's last frame is the target's own rasterisation.
// Measured (N = 30): 0.12 voxel (sphere -> cube), 0.28 (rotated cube), 0.82 at the last frame of the
// rotated prism (its 60-degree edges; mean 0.004 voxel there).
inline void expectEnginesAgree(const Solid& a, const Solid& b, int res) {
  constexpr double maxBound = 1.0;
  MorphOptions opt;
  opt.frames = 6;
  opt.lattice.resolution = res;
  const Frames arrival = run(a, b, opt);
  opt.engine = MorphEngine::Pde;
  for (const auto& r : arrival.records) opt.frameTimes.push_back(r.time);
  const Frames pde = run(a, b, opt);
  ASSERT_EQ(arrival.grids.size(), pde.grids.size());
  // One meaning of "converged" (issue 16): both engines end within the tolerance at the same time.
  EXPECT_TRUE(arrival.result.converged) << arrival.result.note;
  EXPECT_TRUE(pde.result.converged) << pde.result.note;
  EXPECT_LE(pde.records.back().maxDistanceVoxels, opt.tolerance);
  const double h = arrival.grids[0].voxelSize();
  for (size_t n = 0; n < arrival.grids.size(); ++n) {
    // The disagreement volume over the surface area is the mean separation of the two surfaces.
    // Tolerance: 0.15 voxel. The arrival engine is first order in T, the PDE WENO5/RK3; both are
    // consistent discretisations of the same front. Measured: at most 0.024 (sphere -> cube, N = 50)
    // and 0.051 (cube -> cone, N = 40).
    const double sep = disagreement(arrival.grids[n], pde.grids[n]) / arrival.areas[n] / h;
    const double most = maxSeparation(arrival.grids[n], pde.grids[n]);
    std::printf("frame %zu t=%.3f mean separation %.3f voxel, max %.3f voxel\n", n, arrival.records[n].time, sep, most);
    EXPECT_LT(sep, 0.15) << "frame " << n;
    EXPECT_LT(most, maxBound) << "frame " << n;
  }
}

}  // namespace lm::test
