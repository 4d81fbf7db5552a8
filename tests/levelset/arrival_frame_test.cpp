// White-box test of the arrival engine's frame cut: blocks taken as whole tiles without visiting their
// samples must hold exactly what the per-sample formula gives, and the frame's counts must equal a
// brute-force count of the samples that differ from the target.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>

#include "levelmorph/error.h"
#include "levelmorph/rasterise.h"
#include "morph_arrival.h"

namespace lm::detail {
namespace {

// The frame formula, written out again independently of arrivalFrame (docs/ALGORITHMS.md), with the
// sample's class and time from its code (morph_arrival.h).
float expected(uint16_t code, const BlockScale& scale, float vA, float fb, double t, float bg) {
  const SampleClass k = classOf(code, vA < 0, fb < 0);
  const float u = vA < 0 ? std::max(vA, fb) : std::min(vA, fb);
  if (k == kFixed) {
    const float v = std::clamp(fb + (u - fb) * float(std::exp(-t)), std::min(u, fb), std::max(u, fb));
    return std::clamp(v, -bg, bg);
  }
  if (k == kPinned) return std::clamp(u, -bg, bg);
  if (k == kFrozen || code == kNever) return vA;
  // e^{T - t} = e^{b - t} / (1 - c delta), with e^{b - t} = 1 / (u_k e^t) in double, then float.
  const float base = scale.base[k == kGrows ? 0 : 1];
  const float ahead = float(1 / (double(base) * std::exp(t)));
  const float gap = (ahead / (1.0f - float(code) * scale.delta) - 1.0f) * std::fabs(fb);
  return std::clamp(k == kGrows ? gap : -gap, -bg, bg);
}

// A's grid, the target and the arrival solution of a morph at n samples across, with B's band kept
// apart (the solve releases the target's own).
struct Solved {
  SdfGrid ga, gb;
  TargetField target;
  ArrivalSolution sol;
  Solved(const Solid& a, const Solid& b, int n) : ga(latticeOf(a, b, n)), target(b, ga) {
    rasteriseSolid(a, ga);
    gb = target.grid();
    sol = solveArrival(ga, target, nullptr, 0.5 * ga.voxelSize(), 0.5 * ga.voxelSize());
  }
  static SdfGrid latticeOf(const Solid& a, const Solid& b, int n) {
    BBox box = a.bounds();
    box.add(b.bounds());
    LatticeOptions lo;
    lo.resolution = n;
    return makeLattice(box, lo);
  }
};

// Thick growing and shrinking regions, so that many blocks are whole tiles for some frames.
void checkFrames(const Solid& a, const Solid& b) {
  Solved c(a, b, 48);
  const SdfGrid& ga = c.ga;
  const TargetField& target = c.target;
  const ArrivalSolution& sol = c.sol;
  const float bg = ga.background();
  int tiled = 0;
  for (double t = 0; t < 8; t += 0.3) {  // dense, so that some block's tile window opens or closes near a frame
    FrameCounts counts;
    const SdfGrid f = arrivalFrame(ga, target, sol, t, &counts);
    int64_t differ = 0;
    double weighted = 0;
    for (size_t n = 0; n < sol.blocks.size(); ++n) {
      const Coord bc = ga.blockCoord(sol.blocks[n]);
      float scratch[kBlockVoxels];
      const float* fb = target.block(sol.blocks[n], scratch);
      tiled += f.slot(bc) < 0 && c.gb.slot(bc) >= 0 ? 0 : (f.slot(bc) < 0 && t > 0);
      for (int s = 0; s < kBlockVoxels; ++s) {
        const Coord g{bc.i * kBlockDim + (s & 7), bc.j * kBlockDim + ((s >> 3) & 7), bc.k * kBlockDim + (s >> 6)};
        const float want = expected(sol.code[n][size_t(s)], sol.scale[n], ga.value(g), fb[s], t, bg);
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

// The 16-bit codes resolve the front's position finely (morph_arrival.h): one code step at a reached
// sample moves its arrival time by dT, and the front's distance there by dT |f_B|. That is
// kCodeStep e^{T - b} |f_B| / max(1, max |f_B|) voxels: about kCodeStep where the front approaches S_B along
// its normal (|f_B| shrinks as e^{-(T - b)}), more where it runs along S_B inside one block (T - b grows
// while |f_B| does not shrink): a few hundredths of a voxel at the cube's edges here. Bound: 0.05 voxel, a
// tenth of the default convergence tolerance. And no reached sample sits at the top code (saturated)
// except within 0.01 voxel of S_B.
void checkCodes(const Solid& a, const Solid& b, int n) {
  Solved c(a, b, n);
  const SdfGrid& ga = c.ga;
  const ArrivalSolution& sol = c.sol;
  const double h = ga.voxelSize();
  double worst = 0;
  int64_t reached = 0;
  for (size_t m = 0; m < sol.blocks.size(); ++m) {
    float scratch[kBlockVoxels];
    const float* fb = c.target.block(sol.blocks[m], scratch);
    const Coord bc = ga.blockCoord(sol.blocks[m]);
    for (int s = 0; s < kBlockVoxels; ++s) {
      const uint16_t c = sol.code[m][size_t(s)];
      if (c > kMaxCode) continue;
      const Coord g{bc.i * kBlockDim + (s & 7), bc.j * kBlockDim + ((s >> 3) & 7), bc.k * kBlockDim + (s >> 6)};
      const bool inA = ga.value(g) < 0;
      const double f = std::fabs(double(fb[s])) / h;
      ++reached;
      if (c == kMaxCode || double(c + 1) * sol.scale[m].delta >= 1) {
        EXPECT_LT(f, 0.01) << "saturated code " << c << " at " << f << " voxels from S_B";
        continue;
      }
      const double step = arrivalTime(uint16_t(c + 1), inA, sol.scale[m]) - arrivalTime(c, inA, sol.scale[m]);
      worst = std::max(worst, step * f);
    }
  }
  EXPECT_GT(reached, 10000);
  EXPECT_LE(worst, 0.05) << "front resolution of one code step, voxels";
  std::printf("front resolution of one code step: %.3g voxels (over %lld samples)\n", worst, (long long)reached);
}

TEST(ArrivalFrame, CodesResolveTheFrontToAFewHundredthsOfAVoxel) {
  checkCodes(Solid::sphere(0.5), Solid::cube(0.8), 64);
  checkCodes(Solid::sphere(0.15), Solid::cube(0.8), 64);
  checkCodes(Solid::cube(0.8), Solid::sphere(0.1), 64);
}

// Frames cut in order of time after their settled codes and A's leaves are given back are the frames cut
// from the whole solution and A, value for value (a settled block read by mistake would read zeros); a
// frame at another time is refused.
TEST(ArrivalFrame, ReleasedCodesAreNeverRead) {
  const Solid a = Solid::sphere(0.15), b = Solid::cube(0.8);  // a thick growing region
  Solved c(a, b, 128);
  const SdfGrid& ga = c.ga;
  const TargetField& target = c.target;
  ArrivalSolution& sol = c.sol;
  const ArrivalSolution whole = sol;
  SdfGrid released = ga;  // A, whose leaves go as well
  const double tEnd = sol.endTime;
  std::vector<double> times;
  for (int n = 0; n <= 12; ++n) times.push_back(tEnd * n / 12);
  for (size_t n = 0; n < times.size(); ++n) {
    const double t = times[n];
    releaseSettledCodes(sol, times, n);
    if (n > 0) releaseSettledLeaves(sol, released);
    const SdfGrid f = arrivalFrame(released, target, sol, t), g = arrivalFrame(ga, target, whole, t);
    ASSERT_EQ(f.leafCount(), g.leafCount()) << "t=" << t;
    for (size_t l = 0; l < f.blockCount(); ++l) {
      ASSERT_EQ(f.slotLinear(int64_t(l)) >= 0, g.slotLinear(int64_t(l)) >= 0);
      if (f.slotLinear(int64_t(l)) < 0) {
        ASSERT_EQ(f.slotLinear(int64_t(l)), g.slotLinear(int64_t(l)));
        continue;
      }
      const Block &x = f.leaf(f.slotLinear(int64_t(l))), &y = g.leaf(g.slotLinear(int64_t(l)));
      for (int s = 0; s < kBlockVoxels; ++s) ASSERT_EQ(x.v[s], y.v[s]) << "t=" << t << " block " << l;
    }
  }
  // The growing region is several blocks thick: much of it is a leaf of no frame after the first half
  // (44 % of the blocks here; the rest lie near S_B, a leaf of every late frame).
  size_t settled = 0;
  for (int32_t k : sol.lastLeaf) settled += k < 6;
  EXPECT_GT(settled, sol.blocks.size() / 4);
  EXPECT_THROW(arrivalFrame(ga, target, sol, tEnd / 2), Error);  // not one of the frame times kept
}

}  // namespace
}  // namespace lm::detail
