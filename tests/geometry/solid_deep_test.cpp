// Deep and wide CSG trees (issue 14, item 4): a union built one operand at a time, a loop subtracting N
// holes, alternating unions and differences. Building costs O(1) per operator, no walk recurses along a
// chain (describe, distance, bounds, freeing the tree), a wide union is searched through a box tree, and
// every value is bit-identical to the plain fold over the operands in build order.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "levelmorph/error.h"
#include "levelmorph/rasterise.h"
#include "levelmorph/solid.h"
#include "test_support.h"

namespace lm {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Bit equality: == treats -0 and +0 as equal; the fold's choice between them is part of its result.
bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// N small solids scattered in the unit cube (mixed kinds, some on exact coordinates so that samples on
// their surfaces give signed zeros).
std::vector<Solid> scatter(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), r(0.01, 0.06);
  std::vector<Solid> out;
  for (int i = 0; i < n; ++i) {
    const Vec3 at = i % 7 == 0 ? Vec3{0.25 * (i % 5 - 2), 0, 0} : Vec3{u(rng), u(rng), u(rng)};
    const double s = r(rng);
    Solid leaf = i % 3 == 0   ? Solid::sphere(s)
                 : i % 3 == 1 ? Solid::box({s, 1.5 * s, 0.7 * s}).rotatedDeg({10.0 * i, 0, 5})
                              : Solid::cylinder(s, 3 * s);
    out.push_back(leaf.translated(at));
  }
  return out;
}

std::vector<Vec3> probes(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  std::vector<Vec3> p;
  for (int i = 0; i < n; ++i) p.push_back({u(rng), u(rng), u(rng)});
  // Points on some operands' surfaces and centres: distances of exactly 0 and ties between operands.
  for (double x : {-0.5, -0.25, 0.0, 0.25, 0.5}) p.push_back({x, 0, 0});
  return p;
}

// A balanced tree of the same operands: depth log2(N), so it is walked recursively.
Solid balanced(const std::vector<Solid>& s, size_t lo, size_t hi) {
  if (hi - lo == 1) return s[lo];
  const size_t mid = lo + (hi - lo) / 2;
  return balanced(s, lo, mid) | balanced(s, mid, hi);
}

TEST(SolidDeep, ChainedUnionEqualsTheFoldAndTheBalancedTreeBitForBit) {
  const std::vector<Solid> ops = scatter(3000, 1);
  Solid chain = ops[0];
  for (size_t i = 1; i < ops.size(); ++i) chain = chain | ops[i];
  const Solid tree = balanced(ops, 0, ops.size());
  EXPECT_EQ(chain.operands().size(), ops.size());
  EXPECT_EQ(chain.describe(), tree.describe());  // both print as one n-ary union
  for (const Vec3& p : probes(3000, 2)) {
    double fold = ops[0].distance(p);
    for (size_t i = 1; i < ops.size(); ++i) fold = std::min(fold, ops[i].distance(p));
    const double c = chain.distance(p), t = tree.distance(p);
    ASSERT_TRUE(sameBits(c, fold)) << c << " vs " << fold << " at " << p.x << "," << p.y << "," << p.z;
    ASSERT_TRUE(sameBits(t, fold)) << t << " vs " << fold;
  }
  const std::vector<Vec3> p = probes(500, 3);
  std::vector<double> batch(p.size());
  chain.distances(p.data(), p.size(), batch.data());
  for (size_t i = 0; i < p.size(); ++i) ASSERT_TRUE(sameBits(batch[i], chain.distance(p[i])));
}

TEST(SolidDeep, SubtractingManyHolesEqualsTheFold) {
  const std::vector<Solid> holes = scatter(2000, 4);
  const Solid block = Solid::box({1.8, 1.8, 1.8});
  Solid s = block;
  for (const Solid& h : holes) s = s - h;
  const std::vector<Solid> ops = s.operands();
  ASSERT_EQ(ops.size(), holes.size() + 1);  // the minuend, then every subtrahend in order
  for (const Vec3& p : probes(3000, 5)) {
    double fold = block.distance(p);
    for (const Solid& h : holes) fold = std::max(fold, -h.distance(p));
    const double d = s.distance(p);
    ASSERT_TRUE(sameBits(d, fold)) << d << " vs " << fold;
  }
  EXPECT_EQ(s.bounds().lo, block.bounds().lo);
}

// Rasterised, the chain (compiled, searched) and the balanced tree (recursive) give the same grid, byte
// for byte: tiles, leaves and every value (signed zeros included).
TEST(SolidDeep, RasterisedChainEqualsTheBalancedTreeByteForByte) {
  const std::vector<Solid> ops = scatter(600, 10);
  Solid chain = ops[0];
  for (size_t i = 1; i < ops.size(); ++i) chain = chain | ops[i];
  LatticeOptions lo;
  lo.resolution = 48;
  const SdfGrid a = rasterise(chain, lo), b = rasterise(balanced(ops, 0, ops.size()), lo);
  ASSERT_EQ(a.blockCount(), b.blockCount());
  ASSERT_EQ(a.leafCount(), b.leafCount());
  for (int64_t k = 0; k < int64_t(a.blockCount()); ++k) ASSERT_EQ(a.slotLinear(k), b.slotLinear(k));
  for (int32_t l = 0; l < int32_t(a.leafCount()); ++l)
    ASSERT_EQ(std::memcmp(a.leaf(l).v, b.leaf(l).v, sizeof(float) * kBlockVoxels), 0) << "leaf " << l;
}

// Mixed kinds along one path: no chain to flatten, and still no recursion.
TEST(SolidDeep, AlternatingUnionAndDifferenceEqualsTheFold) {
  const std::vector<Solid> ops = scatter(1000, 6);
  Solid s = Solid::sphere(0.3);
  for (size_t i = 0; i < ops.size(); ++i) s = i % 2 ? s - ops[i] : (s | ops[i]) & Solid::cube(2.0);
  for (const Vec3& p : probes(300, 7)) {
    double fold = Solid::sphere(0.3).distance(p);
    const double cube = Solid::cube(2.0).distance(p);
    for (size_t i = 0; i < ops.size(); ++i)
      fold = i % 2 ? std::max(fold, -ops[i].distance(p)) : std::max(std::min(fold, ops[i].distance(p)), cube);
    ASSERT_TRUE(sameBits(s.distance(p), fold));
  }
}

// The sizes: Python overflowed at ~20k differences (describe), Lua at 100k, and a union built
// one operand at a time took 3.9 s for 10k operands and did not finish 100k in 5 minutes (quadratic).
TEST(SolidDeep, HundredThousandOperandsBuildDescribeQueryAndFree) {
  const int n = 100000;
  const auto t0 = Clock::now();
  {
    Solid u = Solid::sphere(0.01);
    Solid d = Solid::cube(2.5);
    std::mt19937_64 at(9);
    std::uniform_real_distribution<double> w(-1, 1);
    for (int i = 1; i < n; ++i) {
      const Solid leaf = Solid::sphere(0.004).translated({w(at), w(at), w(at)});
      u = u | leaf;
      d = d - leaf;
    }
    const double build = secondsSince(t0);
    // Tolerance: O(N) building takes ~0.1 s here; the quadratic one took minutes. 20 s leaves room for a
    // loaded machine and sanitizers.
    EXPECT_LT(build, 20.0);
    EXPECT_GT(u.node().depth, n);  // really a chain
    auto count = [](const std::string& text, const std::string& word) {
      size_t k = 0;
      for (size_t at = text.find(word); at != std::string::npos; at = text.find(word, at + 1)) ++k;
      return k;
    };
    const std::string ud = u.describe(), dd = d.describe();
    EXPECT_EQ(ud.rfind("union(sphere:r=0.01, sphere:r=0.004,at=", 0), 0u) << ud.substr(0, 80);
    EXPECT_EQ(count(ud, "sphere:r="), size_t(n));
    EXPECT_EQ(count(ud, "union("), 1u);                  // one n-ary union
    EXPECT_EQ(count(dd, "difference("), size_t(n - 1));  // differences print nested, as before
    const auto t1 = Clock::now();
    std::mt19937_64 rng(8);
    std::uniform_real_distribution<double> c(-1.1, 1.1);
    double sum = 0;
    for (int q = 0; q < 20000; ++q) {
      const Vec3 p{c(rng), c(rng), c(rng)};
      sum += u.distance(p) + d.distance(p);
    }
    EXPECT_TRUE(std::isfinite(sum));
    // Tolerance: searched, the 2 x 20k queries take ~1.5 s here (~40 us each, mostly cache misses);
    // folding all 100k operands per query takes ~1 ms each, 40 s. 20 s is between, with room for a loaded
    // machine and sanitizers.
    EXPECT_LT(secondsSince(t1), 20.0);
    const BBox b = u.bounds();
    EXPECT_LT(b.lo.x, -0.9);
    EXPECT_GT(b.hi.x, 0.9);
  }  // freeing both chains: recursive release overflowed the stack
  SUCCEED();
}

TEST(SolidDeep, MeshLeafDeepInsideStillRefusesDistance) {
  Solid s = Solid::mesh(test::boxMesh({0, 0, 0}, {1, 1, 1}), "deep.stl");
  for (int i = 0; i < 200; ++i) s = s | Solid::sphere(0.1).translated({0.01 * i, 0, 0});
  EXPECT_FALSE(s.analytic());
  try {
    s.distance({0, 0, 0});
    ADD_FAILURE() << "expected lm::Error";
  } catch (const Error& e) {
    EXPECT_NE(e.problem().find("'deep.stl'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lm
