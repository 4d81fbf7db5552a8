// SdfGrid: lattice geometry, leaves and tiles, sampling and occupancy.
#include "levelmorph/sdf_grid.h"

#include <gtest/gtest.h>

#include "levelmorph/error.h"

namespace lm {
namespace {

SdfGrid smallGrid() { return SdfGrid({0, 0, 0}, 0.5, {3, 2, 2}, 3.0f); }

TEST(SdfGrid, LatticeGeometry) {
  const SdfGrid g = smallGrid();
  EXPECT_EQ(g.voxelDims(), (Coord{24, 16, 16}));
  EXPECT_EQ(g.blockCount(), 12u);
  EXPECT_FLOAT_EQ(g.background(), 1.5f);  // bandwidth * h
  EXPECT_EQ(g.worldOf(Coord{2, 4, 6}), (Vec3{1, 2, 3}));
  EXPECT_EQ(g.indexOf({1, 2, 3}), (Vec3{2, 4, 6}));
  for (int64_t l = 0; l < int64_t(g.blockCount()); ++l) EXPECT_EQ(g.blockLinear(g.blockCoord(l)), l);
}

TEST(SdfGrid, CoveringPadsTheBoxByTheBand) {
  const BBox box{{-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}};
  const double h = SdfGrid::voxelSizeFor(box, 100);
  EXPECT_DOUBLE_EQ(h, 0.01);
  const SdfGrid g = SdfGrid::covering(box, h, 3.0f);
  const BBox w = g.worldBounds();
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(w.lo[a], -0.5 - 4 * h + 1e-12);  // band + 1 voxel of padding
    EXPECT_GE(w.hi[a], 0.5 + 4 * h - 1e-12);
    EXPECT_NEAR(w.lo[a] + w.hi[a], 0.0, 1e-12);  // centred
  }
}

TEST(SdfGrid, EveryPointIsClassifiedThroughTiles) {
  SdfGrid g = smallGrid();
  EXPECT_FALSE(g.inside({0, 0, 0}));
  g.setTile({1, 1, 1}, true);
  EXPECT_TRUE(g.inside({8, 8, 8}));
  EXPECT_FLOAT_EQ(g.value({15, 15, 15}), -1.5f);
  EXPECT_FLOAT_EQ(g.value({-1, 0, 0}), 1.5f);  // outside the domain reads as outside
  EXPECT_EQ(g.insideTileCount(), 1u);
}

TEST(SdfGrid, NewLeavesTakeTheirTileValueAndKeepOldLeaves) {
  SdfGrid g = smallGrid();
  g.setTile({1, 0, 0}, true);
  g.setLeaves({g.blockLinear({0, 0, 0}), g.blockLinear({1, 0, 0})});
  ASSERT_EQ(g.leafCount(), 2u);
  EXPECT_FLOAT_EQ(g.value({0, 0, 0}), 1.5f);
  EXPECT_FLOAT_EQ(g.value({9, 1, 1}), -1.5f);
  g.leaf(0).v[localIndex(1, 2, 3)] = 0.25f;
  // Adding a leaf keeps the values of the existing ones; dropping one turns it into a tile of its sign.
  g.setLeaves({g.blockLinear({0, 0, 0}), g.blockLinear({2, 1, 1})});
  EXPECT_FLOAT_EQ(g.value({1, 2, 3}), 0.25f);
  EXPECT_EQ(g.slot({1, 0, 0}), SdfGrid::kInsideTile);
  EXPECT_THROW(g.setLeaves({5, 3}), Error);  // must be sorted
}

TEST(SdfGrid, AdoptedLeavesReplaceTheOldOnesAsGiven) {
  SdfGrid g = smallGrid();
  g.setLeaves({g.blockLinear({1, 0, 0})});
  for (float& v : g.leaf(0).v) v = -0.5f;  // an inside leaf that the adoption drops
  LeafArray values(2);
  for (int s = 0; s < kBlockVoxels; ++s) values[0].v[s] = 0.125f, values[1].v[s] = -0.25f;
  g.adoptLeaves({g.blockLinear({0, 0, 0}), g.blockLinear({2, 1, 1})}, std::move(values));
  ASSERT_EQ(g.leafCount(), 2u);
  EXPECT_FLOAT_EQ(g.value({3, 4, 5}), 0.125f);
  EXPECT_FLOAT_EQ(g.value({17, 9, 8}), -0.25f);
  EXPECT_EQ(g.slot({1, 0, 0}), SdfGrid::kInsideTile);  // the dropped leaf keeps its side
  EXPECT_EQ(g.leafLinear(1), g.blockLinear({2, 1, 1}));
  EXPECT_THROW(g.adoptLeaves({3, 1}, LeafArray(2)), Error);  // must be sorted
  EXPECT_THROW(g.adoptLeaves({1}, LeafArray(2)), Error);     // one index per leaf
}

TEST(SdfGrid, CompactTurnsLeavesBeyondTheBandIntoTiles) {
  SdfGrid g = smallGrid();
  g.setLeaves({0, 1, 2});
  for (float& v : g.leaf(1).v) v = -1.5f;  // all at -background: an inside tile
  g.leaf(2).v[7] = 0.1f;                   // one sample in the band: stays a leaf
  g.compact();
  EXPECT_EQ(g.leafCount(), 1u);
  EXPECT_EQ(g.slot(g.blockCoord(1)), SdfGrid::kInsideTile);
  EXPECT_EQ(g.slot(g.blockCoord(0)), SdfGrid::kOutsideTile);
  EXPECT_FLOAT_EQ(g.leaf(0).v[7], 0.1f);
}

TEST(SdfGrid, TrilinearSampleIsExactForLinearFields) {
  SdfGrid g({0, 0, 0}, 1.0, {1, 1, 1}, 8.0f);
  g.setLeaves({0});
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) g.leaf(0).v[localIndex(x, y, z)] = 0.5f * x - 0.25f * y + 0.125f * z - 1;
  EXPECT_NEAR(g.sample({2.5, 3.25, 4.75}), 0.5 * 2.5 - 0.25 * 3.25 + 0.125 * 4.75 - 1, 1e-6);
}

TEST(SdfGrid, CellOccupancyIsVacantOccupiedOrCut) {
  SdfGrid g = smallGrid();
  g.setTile({1, 0, 0}, true);
  g.setLeaves({g.blockLinear({0, 0, 0})});
  g.leaf(0).v[localIndex(3, 3, 3)] = -0.2f;
  EXPECT_EQ(g.cellOccupancy({0, 0, 0}), Occupancy::Vacant);
  EXPECT_EQ(g.cellOccupancy({3, 3, 3}), Occupancy::Cut);
  EXPECT_EQ(g.cellOccupancy({2, 2, 2}), Occupancy::Cut);
  EXPECT_EQ(g.cellOccupancy({10, 2, 2}), Occupancy::Occupied);
  EXPECT_EQ(g.cellOccupancy({7, 2, 2}), Occupancy::Cut);  // straddles the tile boundary
}

TEST(SdfGrid, RefusesImpossibleLattices) {
  EXPECT_THROW(SdfGrid({0, 0, 0}, 0.0, {1, 1, 1}), Error);
  EXPECT_THROW(SdfGrid({0, 0, 0}, 1.0, {0, 1, 1}), Error);
  EXPECT_THROW(SdfGrid({0, 0, 0}, 1.0, {1, 1, 1}, 0.5f), Error);
  EXPECT_THROW(SdfGrid({0, 0, 0}, 1e-9, {1 << 12, 1 << 12, 1 << 12}), Error);  // 2^36 blocks
  EXPECT_THROW(requireMemory(1e30, "--res", "a grid"), Error);
}

}  // namespace
}  // namespace lm
