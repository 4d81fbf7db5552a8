// Shared by the fast and slow engine-agreement tests: run both engines at the same frame times and
// compare their shapes frame by frame.
#pragma once
#include <gtest/gtest.h>

#include <cstdio>

#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/morph.h"

namespace lm::test {

struct Frames {
  std::vector<SdfGrid> grids;
  std::vector<FrameRecord> records;
  std::vector<double> areas;
};

inline Frames run(const Solid& a, const Solid& b, const MorphOptions& opt) {
  Frames f;
  morph(a, b, opt, [&](const SdfGrid& g, FrameRecord& r) {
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

inline void expectEnginesAgree(const Solid& a, const Solid& b, int res) {
  MorphOptions opt;
  opt.frames = 6;
  opt.lattice.resolution = res;
  const Frames arrival = run(a, b, opt);
  opt.engine = MorphEngine::Pde;
  for (const auto& r : arrival.records) opt.frameTimes.push_back(r.time);
  const Frames pde = run(a, b, opt);
  ASSERT_EQ(arrival.grids.size(), pde.grids.size());
  const double h = arrival.grids[0].voxelSize();
  for (size_t n = 0; n < arrival.grids.size(); ++n) {
    // The disagreement volume over the surface area is the mean separation of the two surfaces.
    // Tolerance: 0.15 voxel. The arrival engine is first order in T, the PDE WENO5/RK3; both are
    // consistent discretisations of the same front. Measured: at most 0.024 (sphere -> cube, N = 50)
    // and 0.051 (cube -> cone, N = 40).
    const double sep = disagreement(arrival.grids[n], pde.grids[n]) / arrival.areas[n] / h;
    std::printf("frame %zu t=%.3f mean separation %.3f voxel\n", n, arrival.records[n].time, sep);
    EXPECT_LT(sep, 0.15) << "frame " << n;
  }
}

}  // namespace lm::test
