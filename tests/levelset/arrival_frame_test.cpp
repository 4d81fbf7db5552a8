// White-box test of the arrival engine's frame cut: blocks taken as whole tiles without visiting their
// samples must hold exactly what the per-sample formula gives, and the frame's counts must equal a
// brute-force count of the samples that differ from the target.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>

#include "fast_expm1.h"
#include "levelmorph/rasterise.h"
#include "morph_arrival.h"

namespace lm::detail {
namespace {

// The frame formula, written out again independently of arrivalFrame (docs/ALGORITHMS.md).
float expected(uint8_t k, float T, float vA, float fb, double t, float bg) {
  if (k == kFixed) {
    const float u = vA < 0 ? std::max(vA, fb) : std::min(vA, fb);
    const float v = std::clamp(fb + (u - fb) * float(std::exp(-t)), std::min(u, fb), std::max(u, fb));
    return std::clamp(v, -bg, bg);
  }
  if (k == kPinned) return std::clamp(vA < 0 ? std::max(vA, fb) : std::min(vA, fb), -bg, bg);
  if (k == kFrozen || std::isinf(T)) return vA;
  // T - t in float from t's two float parts, clamped to [-80, 30], through the engine's e^x - 1 (whose
  // accuracy is tested below against std::expm1).
  const float hi = float(t), lo = float(t - double(hi));
  const float gap = expm1Fast(std::clamp((T - hi) - lo, -80.0f, 30.0f)) * std::fabs(fb);
  return std::clamp(k == kGrows ? gap : -gap, -bg, bg);
}

// Thick growing and shrinking regions, so that many blocks are whole tiles for some frames.
void checkFrames(const Solid& a, const Solid& b) {
  BBox box = a.bounds();
  box.add(b.bounds());
  LatticeOptions lo;
  lo.resolution = 48;
  const SdfGrid lattice = makeLattice(box, lo);
  SdfGrid ga = lattice;
  rasteriseSolid(a, ga);
  TargetField target(b, lattice);
  const ArrivalSolution sol = solveArrival(ga, target, nullptr);
  const float bg = ga.background();
  int tiled = 0;
  for (double t = 0; t < 8; t += 0.3) {  // dense, so that some block's tile window opens or closes near a frame
    FrameCounts counts;
    const SdfGrid f = arrivalFrame(ga, target, sol, t, &counts);
    int64_t differ = 0;
    double weighted = 0;
    for (size_t n = 0; n < sol.blocks.size(); ++n) {
      const Coord bc = ga.blockCoord(sol.blocks[n]);
      const float* fb = target.block(sol.blocks[n]);
      tiled += f.slot(bc) < 0 && target.grid().slot(bc) >= 0 ? 0 : (f.slot(bc) < 0 && t > 0);
      for (int s = 0; s < kBlockVoxels; ++s) {
        const Coord g{bc.i * kBlockDim + (s & 7), bc.j * kBlockDim + ((s >> 3) & 7), bc.k * kBlockDim + (s >> 6)};
        const float want = expected(sol.cls[n][size_t(s)], sol.time[n].v[s], ga.value(g), fb[s], t, bg);
        // Exact: a tile must stand for values that are all at the clamp, a leaf holds the formula.
        ASSERT_EQ(f.value(g), want) << "t=" << t << " block " << sol.blocks[n] << " sample " << s;
        const bool d = (want < 0) != (fb[s] < 0);
        differ += d;
        weighted += d ? std::fabs(double(fb[s])) : 0.0;
      }
    }
    EXPECT_EQ(counts.differ, differ) << "t=" << t;
    EXPECT_NEAR(counts.weighted, weighted, 1e-9 * weighted) << "t=" << t;  // summation order only
  }
  EXPECT_GT(tiled, 0);  // the test exercised the tile windows
}

TEST(ArrivalFrame, TilesAndCountsMatchThePerSampleFormulaGrowing) {
  checkFrames(Solid::sphere(0.15), Solid::cube(0.8));
}

TEST(ArrivalFrame, TilesAndCountsMatchThePerSampleFormulaShrinking) {
  checkFrames(Solid::sphere(0.5), Solid::cube(0.25));
}

// Every 97th float of either sign with magnitude in [1e-30, 80] (about 22 million values, every binade), and the
// neighbourhood of the reduction's seams (|x| = k ln2 / 2): within 2 units in the last place of libm's expm1f, which is
// itself correctly rounded or nearly so. Tolerance: the Taylor truncation (6e-9) and the Cody-Waite
// reduction each cost under an ulp.
TEST(ArrivalFrame, FastExpm1IsWithinTwoUlpOfLibm) {
  auto ulps = [](float a, float b) {
    const auto ia = std::bit_cast<int32_t>(a), ib = std::bit_cast<int32_t>(b);
    return (ia < 0) == (ib < 0) ? std::abs(int64_t(ia) - int64_t(ib)) : int64_t(1) << 40;
  };
  int64_t worst = 0;
  float at = 0;
  auto check = [&](float x) {
    const int64_t u = ulps(expm1Fast(x), std::expm1(x));
    if (u > worst) worst = u, at = x;
  };
  for (int32_t m = std::bit_cast<int32_t>(1e-30f); m <= std::bit_cast<int32_t>(80.0f); m += 97) {
    check(std::bit_cast<float>(m));
    check(-std::bit_cast<float>(m));
  }
  for (int k = -100; k <= 100; ++k)
    for (int d = -64; d <= 64; ++d) check(std::nextafter(float(k * 0.34657359), d < 0 ? -100.0f : 100.0f) + d * 1e-7f);
  EXPECT_LE(worst, 2) << "at x = " << at;
}

}  // namespace
}  // namespace lm::detail
