// Shared by the fast and slow tests of morphs onto targets with inclined sharp edges (issue 16): rotated
// boxes, prisms and cylinders at arbitrary orientations must converge at the default tolerance with the
// default engine, and the last frame must be the target as the lattice represents it.
#pragma once
#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>

#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/morph.h"
#include "levelmorph/rasterise.h"

namespace lm::test {

struct EdgeTarget {
  const char* name;
  Solid solid;
  double volume;  // exact
};

inline std::vector<EdgeTarget> edgeTargets() {
  return {{"cube", Solid::cube(0.8), 0.512},
          {"prism", Solid::prism(0.8, 0.6), std::sqrt(3.0) / 4 * 0.64 * 0.6},
          {"cylinder", Solid::cylinder(0.3, 0.8), std::numbers::pi * 0.09 * 0.8}};
}

// Five arbitrary orientations (degrees about x, y, z): no edge or face along a lattice axis.
inline std::vector<Vec3> edgeOrientations() {
  return {{30, 20, 10}, {17, 41, 5}, {-52, 33, 71}, {8, -67, 23}, {71, 14, -38}};
}

// Sphere -> each rotated target at N: converged at tolerance 0.5, the last frame within 0.5 voxel of the
// target, its volume within 0.5% of the target's exact volume (the goal), and within 0.15% of the
// volume of the target's own rasterisation on the same lattice: the last frame is the target as the
// lattice represents it. Bound: the last frame is cut where the front is within 0.01 voxel of S_B, which
// moves the volume by at most 0.01 h area / volume (0.18% for the prism at N = 50); measured at most
// 0.07% (prism, N = 50), while the rasterisations themselves are 0.23-0.48% below the exact volumes at
// N = 50 (marching cubes cuts the edges).
inline void expectEdgesConverge(int res) {
  for (const EdgeTarget& t : edgeTargets())
    for (const Vec3& rot : edgeOrientations()) {
      SCOPED_TRACE(std::string(t.name) + " rotated " + std::to_string(rot.x) + "," + std::to_string(rot.y) + "," +
                   std::to_string(rot.z) + " N=" + std::to_string(res));
      MorphOptions opt;
      opt.frames = 3;
      opt.lattice.resolution = res;
      double volume = 0;
      int n = 0;
      const MorphResult r =
          morph(Solid::sphere(0.5), t.solid.rotatedDeg(rot), opt, [&](const SdfGrid& g, FrameRecord&) {
            if (++n == opt.frames) volume = analyse(extractSurface(g)).volume;
          });
      const FrameRecord& last = r.frames.back();
      BBox box = Solid::sphere(0.5).bounds();
      box.add(t.solid.rotatedDeg(rot).bounds());
      SdfGrid raster = makeLattice(box, opt.lattice);
      rasteriseSolid(t.solid.rotatedDeg(rot), raster);
      const double rasterVolume = analyse(extractSurface(raster)).volume;
      std::printf("%-8s rot %4g,%4g,%4g N=%d: %s, %.4f voxel, volume %+.3f%% (rasterised target %+.3f%%)\n", t.name,
                  rot.x, rot.y, rot.z, res, r.converged ? "converged" : "NOT converged", last.maxDistanceVoxels,
                  100 * (volume - t.volume) / t.volume, 100 * (rasterVolume - t.volume) / t.volume);
      EXPECT_TRUE(r.converged) << r.note;
      EXPECT_LE(last.maxDistanceVoxels, 0.5);
      EXPECT_NEAR(volume, t.volume, 0.005 * t.volume);
      EXPECT_NEAR(volume, rasterVolume, 0.0015 * rasterVolume);
    }
}

}  // namespace lm::test
