// Memory follows the surface, not the volume: the bound for a sphere at N = 1000.
#include <gtest/gtest.h>

#include "levelmorph/rasterise.h"

namespace lm {
namespace {

TEST(MemorySlow, SphereAtN1000FitsWellUnderOneGigabyte) {
  SdfGrid g = rasterise(Solid::sphere(0.5), LatticeOptions{.voxel = 0, .resolution = 1000});
  const double mib = double(g.memoryBytes()) / (1 << 20);
  std::printf("sphere at N = 1000: %zu leaves, %.0f MiB\n", g.leafCount(), mib);
  // A dense float grid would take 3.8 GiB; the band of a sphere of 500 voxels radius takes about
  // 4 pi 500^2 * 2 * 3 voxels ~ 19 M values in whole blocks. Bound: 512 MiB, "well under 1 GB".
  EXPECT_LT(mib, 512);
}

}  // namespace
}  // namespace lm
