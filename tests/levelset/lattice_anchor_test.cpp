// The lattice of a shape and of the same shape moved by a fraction of a voxel: centred on the shape (the
// default) the move changes no sample, so a repeatability study learns nothing from it; anchored in world
// space (LatticeOptions::anchor) the samples change. docs/FLOW.md, "Repeatability".
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "levelmorph/error.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/rasterise.h"

namespace lm {
namespace {

// Largest |difference| between the samples of two lattices with the same dimensions, index by index.
double largestDifference(const SdfGrid& a, const SdfGrid& b) {
  const Coord d = a.voxelDims();
  double worst = 0;
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i < d.i; ++i) worst = std::max(worst, double(std::fabs(a.value({i, j, k}) - b.value({i, j, k}))));
  return worst;
}

// Distance of x from the nearest multiple of h, in voxels.
double offLattice(double x, double h) { return std::fabs(x / h - std::round(x / h)); }

constexpr double kH = 0.025;                   // 40 voxels across a unit sphere
constexpr double kShift = 0.37 * kH;           // a fraction of a voxel, off every simple ratio
const Vec3 kMove{kShift, 0.5 * kH, 0.2 * kH};  // moved on every axis

TEST(LatticeAnchor, CentredLatticeMovesWithTheShape) {
  const Solid s = Solid::sphere(0.5), moved = s.translated(kMove);
  SdfGrid a = makeLattice(s.bounds(), LatticeOptions{kH}), b = makeLattice(moved.bounds(), LatticeOptions{kH});
  ASSERT_EQ(a.voxelDims().i, b.voxelDims().i);
  // The origin moves by the move itself (to rounding): the lattice is centred on the box.
  for (int ax = 0; ax < 3; ++ax) EXPECT_NEAR(b.origin()[ax] - a.origin()[ax], kMove[ax], 1e-12);
  rasteriseSolid(s, a);
  rasteriseSolid(moved, b);
  // Float samples of the same distances: equal to float rounding (1e-6 of the voxel is far below it).
  EXPECT_LT(largestDifference(a, b), 1e-6 * kH);
}

TEST(LatticeAnchor, AnchoredLatticeStaysInWorldSpace) {
  const Solid s = Solid::sphere(0.5), moved = s.translated(kMove);
  LatticeOptions opt{kH};
  opt.anchor = Vec3{0.1, -0.2, 0.3};
  SdfGrid a = makeLattice(s.bounds(), opt), b = makeLattice(moved.bounds(), opt);
  for (int ax = 0; ax < 3; ++ax) {
    // Both origins on the anchor's lattice (to the rounding of a few hundred additions of h).
    EXPECT_LT(offLattice(a.origin()[ax] - (*opt.anchor)[ax], kH), 1e-9);
    EXPECT_LT(offLattice(b.origin()[ax] - (*opt.anchor)[ax], kH), 1e-9);
    // And each covers its shape with the band plus one voxel on both sides, as the centred lattice does.
    const BBox need = moved.bounds().padded((opt.bandwidth + 1.0) * kH);
    EXPECT_LE(b.origin()[ax], need.lo[ax] + 1e-12);
    EXPECT_GE(b.worldBounds().hi[ax], need.hi[ax] - 1e-12);
  }
  rasteriseSolid(s, a);
  rasteriseSolid(moved, b);
  // Relative to the shape the lattice has moved: the samples at the same index (the same place relative
  // to the centred lattice's shape, above) now differ, near the surface by up to the move's length
  // (0.64 voxel here); more than a tenth of it is far above float rounding and far below the move.
  ASSERT_EQ(a.voxelDims().i, b.voxelDims().i);
  ASSERT_EQ(a.voxelDims().j, b.voxelDims().j);
  ASSERT_EQ(a.voxelDims().k, b.voxelDims().k);
  const double length = std::sqrt(kMove.x * kMove.x + kMove.y * kMove.y + kMove.z * kMove.z);
  EXPECT_GT(largestDifference(a, b), 0.1 * length);
}

// A box whose faces fall on samples has phi exactly 0 there, and marching cubes cuts a voxel-wide chamfer
// along every convex edge. Centred on a unit box, the lattice of an odd --res put every face on samples (area
// 5.929 at res 99 against 5.965 at res 100): the centred lattice is moved half a voxel on such an axis.
TEST(LatticeAnchor, CentredLatticeKeepsABoxsFacesOffItsSamples) {
  for (const Vec3 size : {Vec3{1, 1, 1}, Vec3{1, 0.37, 0.5}}) {
    for (int res : {99, 100, 101}) {
      const Solid box = Solid::box(size);
      const BBox b = box.bounds();
      LatticeOptions opt;
      opt.resolution = res;
      SdfGrid g = makeLattice(b, opt);
      const double h = g.voxelSize();
      const BBox need = b.padded((opt.bandwidth + 1.0) * h);
      for (int ax = 0; ax < 3; ++ax) {
        EXPECT_GE(offLattice(b.lo[ax] - g.origin()[ax], h), 0.25 - 1e-9) << "res " << res << " axis " << ax;
        EXPECT_GE(offLattice(b.hi[ax] - g.origin()[ax], h), 0.25 - 1e-9) << "res " << res << " axis " << ax;
        EXPECT_LE(g.origin()[ax], need.lo[ax] + 1e-12);
        EXPECT_GE(g.worldBounds().hi[ax], need.hi[ax] - 1e-12);
      }
      rasteriseSolid(box, g);
      const MeshStats s = analyse(extractSurface(g));
      // Rounded within a voxel, the 12 edges lose about 0.3 h of area per unit length (measured: 0.035 for
      // the unit cube at h = 0.01); with the faces on samples, chamfered, about 0.6 h (0.071). The bound is
      // halfway; the volume within 1 %.
      const double edges = 4 * (size.x + size.y + size.z);
      const double area = 2 * (size.x * size.y + size.y * size.z + size.z * size.x);
      EXPECT_GT(s.area, area - 0.45 * edges * h) << "res " << res;
      EXPECT_NEAR(s.volume, size.x * size.y * size.z, 0.01 * size.x * size.y * size.z) << "res " << res;
    }
  }
}

TEST(LatticeAnchor, RefusesANonFiniteAnchor) {
  LatticeOptions opt{kH};
  opt.anchor = Vec3{std::numeric_limits<double>::quiet_NaN(), 0, 0};
  EXPECT_THROW(makeLattice(Solid::sphere(0.5).bounds(), opt), Error);
}

}  // namespace
}  // namespace lm
