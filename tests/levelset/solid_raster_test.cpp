// Rasterising solids: analytic trees sample-exact in the band, tiles with the right sign, CSG on grids,
// mesh leaves inside CSG trees, determinism and progress.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "levelmorph/error.h"
#include "levelmorph/rasterise.h"
#include "test_support.h"

namespace lm {
namespace {

double clampBand(double d, const SdfGrid& g) {
  const double bg = g.background();
  return std::clamp(d, -bg, bg);
}

template <class F>
void forEachSample(const SdfGrid& g, F f) {
  const Coord d = g.voxelDims();
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i < d.i; ++i) f(Coord{i, j, k});
}

struct BlockCheck {
  double worstLeafError = 0;  // max |value - clamp(exact)| over leaf samples
  size_t leaves = 0, insideTiles = 0, outsideTiles = 0;
  size_t badTileSamples = 0;  // tile samples whose clamped exact value differs from the tile's
  size_t uselessLeaves = 0;   // leaves with no sample strictly inside the band (compact() missed them)
};

// Checks every sample of every block against the analytic distance.
BlockCheck checkAgainstAnalytic(const SdfGrid& g, const Solid& s) {
  BlockCheck r;
  const float bg = g.background();
  for (int64_t lin = 0; lin < int64_t(g.blockCount()); ++lin) {
    const Coord b = g.blockCoord(lin);
    const int32_t slot = g.slotLinear(lin);
    bool anyInBand = false;
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x) {
          const Coord ijk{b.i * kBlockDim + x, b.j * kBlockDim + y, b.k * kBlockDim + z};
          const double exact = clampBand(s.distance(g.worldOf(ijk)), g);
          const float v = g.value(ijk);
          if (slot >= 0) {
            r.worstLeafError = std::max(r.worstLeafError, std::fabs(double(v) - exact));
            anyInBand |= std::fabs(v) < bg;
          } else {
            // A tile holds +-background, and every sample of it must be at least that far on that side.
            const double tile = slot == SdfGrid::kInsideTile ? -double(bg) : double(bg);
            if (exact != tile) ++r.badTileSamples;
          }
        }
    if (slot >= 0) {
      ++r.leaves;
      if (!anyInBand) ++r.uselessLeaves;
    } else {
      ++(slot == SdfGrid::kInsideTile ? r.insideTiles : r.outsideTiles);
    }
  }
  return r;
}

// Issue acceptance: sphere, box and torus at N = 100. Tolerance 1e-4 h: values are computed in double
// and stored as float32; at h = 0.01 float rounding of |values| <= 0.03 is ~2e-9 << 1e-6 = 1e-4 h.
TEST(RasteriseSolid, AcceptanceSphereBoxTorusAtN100) {
  const std::vector<std::pair<std::string, Solid>> solids = {
      {"sphere", Solid::sphere(0.5)},
      {"box", Solid::box({1.0, 0.6, 0.4})},
      {"torus", Solid::torus(0.4, 0.1)},
  };
  for (const auto& [name, s] : solids) {
    SCOPED_TRACE(name);
    const SdfGrid g = rasterise(s, LatticeOptions{});
    const double h = g.voxelSize();
    EXPECT_NEAR(h, s.bounds().maxExtent() / 100, 1e-15);
    const BlockCheck r = checkAgainstAnalytic(g, s);
    EXPECT_GT(r.leaves, 0u);
    EXPECT_GT(r.insideTiles + r.outsideTiles, 0u);
    EXPECT_LE(r.worstLeafError, 1e-4 * h) << "worst leaf error " << r.worstLeafError;
    EXPECT_EQ(r.badTileSamples, 0u);
    EXPECT_EQ(r.uselessLeaves, 0u);
    if (name != "torus") {
      EXPECT_GT(r.insideTiles, 0u);  // the torus tube is too thin for inside tiles
    }
    RecordProperty(name + "_worst_leaf_error_over_h", std::to_string(r.worstLeafError / h));
    std::printf("[ measure  ] %s N=100: %zu leaves, %zu inside / %zu outside tiles, worst leaf error %.3g h\n",
                name.c_str(), r.leaves, r.insideTiles, r.outsideTiles, r.worstLeafError / h);
  }
}

std::vector<std::pair<std::string, Solid>> assortedSolids() {
  const Solid sph = Solid::sphere(0.5);
  const Solid box = Solid::box({0.8, 0.5, 0.3}).rotatedDeg({20, 30, 40}).translated({0.3, 0, 0});
  return {
      {"sphere", sph},
      {"box", Solid::box({0.8, 0.4, 0.2})},
      {"cylinder", Solid::cylinder(0.3, 1)},
      {"cone", Solid::cone(0.5, 1)},
      {"torus", Solid::torus(0.4, 0.1)},
      {"prism", Solid::prism(0.5, 0.6)},
      {"capsule", Solid::capsule(0.2, 0.6)},
      {"scaled rotated cone", Solid::cone(0.5, 1).scaled(0.7).rotatedDeg({45, 0, 10}).translated({1, 2, 3})},
      {"union", sph | box},
      {"intersection", sph & box},
      {"difference", sph - box},
      {"nested", (sph - Solid::cylinder(0.2, 2).rotatedDeg({90, 0, 0})) | Solid::torus(0.6, 0.05)},
  };
}

// Brute force over every sample of the domain on a small grid: the grid's inside/outside answer equals
// the sign of the analytic distance, and leaf samples equal the clamped distance (tolerance 1e-4 h).
TEST(RasteriseSolid, EverySampleClassifiedCorrectlyOnSmallGrids) {
  for (const auto& [name, s] : assortedSolids()) {
    SCOPED_TRACE(name);
    LatticeOptions opt;
    opt.resolution = 24;
    const SdfGrid g = rasterise(s, opt);
    size_t wrong = 0, samples = 0;
    forEachSample(g, [&](const Coord& c) {
      ++samples;
      if (g.inside(c) != (s.distance(g.worldOf(c)) < 0)) ++wrong;
    });
    EXPECT_EQ(wrong, 0u) << "of " << samples;
    const BlockCheck r = checkAgainstAnalytic(g, s);
    EXPECT_LE(r.worstLeafError, 1e-4 * g.voxelSize());
    EXPECT_EQ(r.badTileSamples, 0u);
    EXPECT_EQ(r.uselessLeaves, 0u);
  }
}

// Grid CSG of two analytic rasters equals the raster of the analytic CSG, sample for sample and block
// for block (exactly: clamping and float rounding are monotone, so they commute with min and max).
TEST(RasteriseSolid, GridCsgEqualsAnalyticCsg) {
  const Solid a = Solid::sphere(0.45).translated({-0.1, 0, 0});
  const Solid b = Solid::box({0.6, 0.6, 0.6}).rotatedDeg({0, 30, 15}).translated({0.25, 0.05, 0});
  const SdfGrid lattice = makeLattice((a | b).bounds(), LatticeOptions{0, 40});
  SdfGrid ga = lattice, gb = lattice;
  rasteriseSolid(a, ga);
  rasteriseSolid(b, gb);
  struct Op {
    std::string name;
    Solid solid;
    void (*f)(SdfGrid&, const SdfGrid&);
  };
  const std::vector<Op> ops = {
      {"union", a | b, csgUnion}, {"intersect", a & b, csgIntersect}, {"subtract", a - b, csgSubtract}};
  for (const auto& op : ops) {
    SCOPED_TRACE(op.name);
    SdfGrid combined = ga;
    op.f(combined, gb);
    SdfGrid direct = lattice;
    rasteriseSolid(op.solid, direct);
    ASSERT_EQ(combined.blockCount(), direct.blockCount());
    size_t slotMismatch = 0, valueMismatch = 0;
    for (int64_t lin = 0; lin < int64_t(direct.blockCount()); ++lin) {
      const int32_t s1 = combined.slotLinear(lin), s2 = direct.slotLinear(lin);
      if ((s1 >= 0) != (s2 >= 0) || (s1 < 0 && s1 != s2)) ++slotMismatch;
    }
    forEachSample(direct, [&](const Coord& c) {
      if (combined.value(c) != direct.value(c)) ++valueMismatch;
    });
    EXPECT_EQ(slotMismatch, 0u);
    EXPECT_EQ(valueMismatch, 0u);
    EXPECT_EQ(combined.leafCount(), direct.leafCount());
  }
  // Different lattices are refused.
  SdfGrid other = makeLattice(a.bounds(), LatticeOptions{0, 40});
  EXPECT_THROW(csgUnion(other, gb), Error);
}

TEST(RasteriseSolid, ReplacesPreviousLatticeValues) {
  const Solid a = Solid::sphere(0.5);
  SdfGrid g = makeLattice(a.bounds().padded(0.3), LatticeOptions{0, 30});
  SdfGrid fresh = g;
  rasteriseSolid(Solid::torus(0.5, 0.2), g);  // leave leaves and inside tiles behind
  rasteriseSolid(a, g);
  rasteriseSolid(a, fresh);
  ASSERT_EQ(g.leafCount(), fresh.leafCount());
  size_t diff = 0;
  forEachSample(g, [&](const Coord& c) { diff += g.value(c) != fresh.value(c); });
  EXPECT_EQ(diff, 0u);
}

TEST(RasteriseSolid, DeterministicAcrossThreadCounts) {
  const Solid s = (Solid::sphere(0.5) - Solid::cube(0.6).rotatedDeg({10, 20, 30})) | Solid::torus(0.55, 0.08);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const SdfGrid one = rasterise(s, LatticeOptions{0, 48});
  omp_set_num_threads(std::max(2, saved));
  const SdfGrid many = rasterise(s, LatticeOptions{0, 48});
  omp_set_num_threads(saved);
  ASSERT_EQ(one.leafCount(), many.leafCount());
  for (int32_t l = 0; l < int32_t(one.leafCount()); ++l) {
    ASSERT_EQ(one.leafLinear(l), many.leafLinear(l));
    ASSERT_EQ(std::memcmp(one.leaf(l).v, many.leaf(l).v, sizeof(Block)), 0);
  }
}

TEST(RasteriseSolid, ProgressFromCallingThreadMonotone) {
  const std::thread::id caller = std::this_thread::get_id();
  std::vector<double> fractions;
  bool otherThread = false, otherStage = false;
  ProgressFn p = [&](std::string_view stage, double f) {
    otherThread |= std::this_thread::get_id() != caller;
    otherStage |= stage != "rasterise";
    fractions.push_back(f);
  };
  rasterise(Solid::sphere(0.5) | Solid::torus(0.6, 0.1), LatticeOptions{0, 80}, p);
  rasterise(Solid::mesh(test::boxMesh({-0.4, -0.4, -0.4}, {0.4, 0.4, 0.4})) - Solid::sphere(0.45),
            LatticeOptions{0, 40}, p);
  EXPECT_FALSE(otherThread);
  EXPECT_FALSE(otherStage);
  ASSERT_GE(fractions.size(), 4u);
  EXPECT_EQ(fractions.back(), 1.0);
  for (double f : fractions) {
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0);
  }
}

TEST(RasteriseSolid, EmptyBoundsAreAnError) {
  const Solid disjoint = Solid::sphere(0.1) & Solid::sphere(0.1).translated({5, 0, 0});
  EXPECT_THROW(rasterise(disjoint, LatticeOptions{}), Error);
}

// Mesh leaves: the 12-triangle box mesh has the box's exact distance (distance to its triangles), so a
// tree with a mesh box must match the same tree with an analytic box. Tolerance 1e-4 h on values (both
// are exact up to double arithmetic and the float32 store); the sign must agree at every sample.
TEST(RasteriseSolid, MeshLeavesCombineLikeAnalyticOperands) {
  const Vec3 lo{-0.3, -0.25, -0.2}, hi{0.3, 0.25, 0.2};
  const Solid meshBox = Solid::mesh(test::boxMesh(lo, hi), "box.stl");
  const Solid anaBox = Solid::box(hi - lo).translated((lo + hi) * 0.5);
  const Solid sph = Solid::sphere(0.35).translated({0.2, 0.1, 0});
  const Similarity place = Similarity::scaling(1.5)
                               .then(Similarity::rotationDeg({15, -25, 35}))
                               .then(Similarity::translation({0.1, -0.2, 0.05}));
  struct Pair {
    std::string name;
    Solid withMesh, analytic;
  };
  const std::vector<Pair> pairs = {
      {"mesh alone", meshBox, anaBox},
      {"union", meshBox | sph, anaBox | sph},
      {"intersection", sph & meshBox, sph & anaBox},
      {"difference", sph - meshBox, sph - anaBox},
      {"mesh minus", meshBox - sph, anaBox - sph},
      {"transformed mesh", meshBox.transformed(place) | sph, anaBox.transformed(place) | sph},
      {"transform above csg", (meshBox - sph).transformed(place), (anaBox - sph).transformed(place)},
  };
  for (const auto& pr : pairs) {
    SCOPED_TRACE(pr.name);
    EXPECT_FALSE(pr.withMesh.analytic());
    const SdfGrid lattice = makeLattice(pr.analytic.bounds(), LatticeOptions{0, 40});
    SdfGrid gm = lattice, ga = lattice;
    rasteriseSolid(pr.withMesh, gm);
    rasteriseSolid(pr.analytic, ga);
    const double tol = 1e-4 * lattice.voxelSize();
    double worst = 0;
    size_t signDiff = 0;
    forEachSample(ga, [&](const Coord& c) {
      worst = std::max(worst, std::fabs(double(gm.value(c)) - double(ga.value(c))));
      signDiff += gm.inside(c) != ga.inside(c);
    });
    EXPECT_LE(worst, tol);
    EXPECT_EQ(signDiff, 0u);
  }
}

}  // namespace
}  // namespace lm
