// The target's full distance f_B read through each of its paths (cached blocks, blocks computed on
// use, single samples, batches of samples) and the bound used to prune searches.
#include "levelmorph/target_field.h"

#include <gtest/gtest.h>

#include <cmath>

#include "levelmorph/error.h"
#include "levelmorph/rasterise.h"
#include "test_support.h"

namespace lm {
namespace {

SdfGrid latticeFor(const Solid& s, int n) {
  LatticeOptions lo;
  lo.resolution = n;
  return makeLattice(s.bounds(), lo);
}

// Every path gives the same float for a sample (exactly: the arrival engine reads f_B through all of
// them and compares signs and values), and the bound is at least max |f_B| over the block.
void checkPaths(const Solid& s) {
  const SdfGrid lattice = latticeFor(s, 40);
  TargetField onUse(s, lattice), cached(s, lattice);
  std::vector<int64_t> all(lattice.blockCount());
  for (size_t l = 0; l < all.size(); ++l) all[l] = int64_t(l);
  cached.ensure(all);
  for (int64_t l = 0; l < int64_t(lattice.blockCount()); l += 3) {
    float scratch[kBlockVoxels];
    const float* v = onUse.block(l, scratch);
    const float* c = cached.block(l);
    ASSERT_NE(c, nullptr);
    const Coord b = lattice.blockCoord(l);
    std::vector<Coord> at;
    float most = 0;
    for (int q = 0; q < kBlockVoxels; ++q) {
      const Coord g{b.i * kBlockDim + (q & 7), b.j * kBlockDim + ((q >> 3) & 7), b.k * kBlockDim + (q >> 6)};
      ASSERT_EQ(v[q], c[q]) << s.describe() << " block " << l << " sample " << q;
      ASSERT_EQ(onUse.sample(g), v[q]);
      at.push_back(g);
      most = std::max(most, std::fabs(v[q]));
    }
    std::vector<float> batch(at.size());
    onUse.samples(at.data(), at.size(), batch.data());
    for (size_t q = 0; q < at.size(); ++q) ASSERT_EQ(batch[q], v[q]);
    EXPECT_GE(onUse.blockBound(l), most) << s.describe() << " block " << l;
    EXPECT_EQ(cached.blockBound(l), most);  // cached: the exact maximum
    // The Lipschitz bound is |f_B(centre)| plus the half diagonal: loose by at most the diagonal.
    EXPECT_LE(onUse.blockBound(l), most + std::sqrt(3.0) * kBlockDim * lattice.voxelSize());
  }
}

TEST(TargetField, AllPathsGiveTheSameValuesAnalytic) {
  checkPaths(Solid::cube(0.8));
  checkPaths(Solid::sphere(0.4) - Solid::cylinder(0.15, 1.0).rotatedDeg({90, 0, 0}));
}

TEST(TargetField, AllPathsGiveTheSameValuesMesh) { checkPaths(Solid::mesh(test::boxMesh({0, 0, 0}, {1, 0.7, 0.4}))); }

// An analytic target's band can be released (its values do not come from it); reading the grid
// afterwards is an internal error, not garbage. A mesh target keeps its band, which holds its values.
TEST(TargetField, ReleasedBandIsNotReadAgain) {
  const Solid cube = Solid::cube(0.8);
  const SdfGrid lattice = latticeFor(cube, 40);
  TargetField analytic(cube, lattice);
  const float before = analytic.sample(Coord{20, 20, 20});
  analytic.releaseBand();
  EXPECT_THROW(analytic.grid(), Error);
  EXPECT_EQ(analytic.sample(Coord{20, 20, 20}), before);
  const Solid box = Solid::mesh(test::boxMesh({0, 0, 0}, {1, 0.7, 0.4}));
  TargetField mesh(box, latticeFor(box, 40));
  mesh.releaseBand();
  EXPECT_GT(mesh.grid().leafCount(), 0u);
}

}  // namespace
}  // namespace lm
