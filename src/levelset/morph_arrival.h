// The arrival-time engine of the morph (see morph.h). Internal to lm_levelset.
#pragma once
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "levelmorph/sdf_grid.h"
#include "levelmorph/target_field.h"

namespace lm::detail {

// Which side a sample starts on and which way it changes. Fixed: A and B agree there. Frozen: they
// disagree, but the sample lies outside the morph region (or exactly on S_B), so it keeps A's side.
// Pinned: a fixed sample next to a frozen one: the surface between them is A's, kept, so the sample keeps
// its bound instead of relaxing towards f_B.
enum SampleClass : uint8_t { kFixed = 0, kGrows = 1, kShrinks = 2, kFrozen = 3, kPinned = 4 };

// Arrival times are held as one 16-bit code per sample, which is all the solution keeps per sample (the
// class follows from the code and the sides of A and B; f_B is computed where it is read, or cached by
// the target for meshes). Per block and per changing class (0 grows, 1 shrinks), U = e^{-T} is coded
// against the block's base u = e^{-b}, b a lower bound of the class's times in the block:
//   U = u (1 - c delta),  c = 0 .. kMaxCode,  delta = kCodeStep / max(1, max |f_B| in voxels over the block).
// One step of c moves the front's distance at the sample by kCodeStep e^{T - b} |f_B| / max(1, max |f_B|)
// voxels. Where the front approaches S_B along its normal, |f_B| shrinks as e^{-(T - b)} from at most
// max |f_B| + 1 and that is about kCodeStep, near S_B (where T grows without bound, and the code saturates
// only within about 1e-3 voxel of it) as far from it. Where the front runs along S_B inside one block it
// is more: at most 0.04 voxel in the tests (arrival_frame_test), against a convergence tolerance of 0.5.
inline constexpr double kCodeStep = 1e-3;   // voxels of front distance per code step
inline constexpr uint16_t kNever = 0xFFFF;  // fixed samples, and changing ones never reached
inline constexpr uint16_t kPinnedCode = 0xFFFE, kFrozenCode = 0xFFFD, kMaxCode = 0xFFFC;
using CodeBlock = std::array<uint16_t, kBlockVoxels>;

struct BlockScale {
  float base[2] = {0, 0};  // u per class (grows, shrinks); 0 while the class has no time in the block
  float delta = 0;
};

// The class of a sample from its code and its sides of A and B.
inline SampleClass classOf(uint16_t code, bool inA, bool inB) {
  if (code == kPinnedCode) return kPinned;
  if (code == kFrozenCode) return kFrozen;
  return inA == inB ? kFixed : (inB ? kGrows : kShrinks);
}

// The arrival time of a sample that changes side (+inf when never reached).
inline double arrivalTime(uint16_t code, bool inA, const BlockScale& s) {
  if (code > kMaxCode) return std::numeric_limits<double>::infinity();
  return -std::log(double(s.base[inA ? 1 : 0]) * (1 - double(code) * double(s.delta)));
}

// What frames need to know of a solved block without visiting its samples: the frame times at which
// it is wholly an outside or an inside tile ([lo, hi], empty when lo > hi), and its samples on each
// side of S_B with their summed |f_B| (the symmetric difference and M of a tile block).
struct BlockCut {
  float outLo = -std::numeric_limits<float>::infinity(), outHi = std::numeric_limits<float>::infinity();
  float inLo = -std::numeric_limits<float>::infinity(), inHi = std::numeric_limits<float>::infinity();
  int32_t inB = 0, outB = 0;
  double wInB = 0, wOutB = 0;
};

struct ArrivalSolution {
  std::vector<int64_t> blocks;                                     // blocks where A and B may differ, sorted
  std::vector<int32_t> index;                                      // [grid blockCount] position in `blocks`, or -1
  std::vector<CodeBlock, UninitialisedAllocator<CodeBlock>> code;  // per block: the samples' codes
  std::vector<BlockScale> scale;                                   // per block
  const SdfGrid* region = nullptr;  // the morph region: samples outside it are not measured
  std::vector<BlockCut> cut;        // per block
  // Set by releaseSettledCodes: the frame times, per block the last of them at which it is not a whole
  // tile (-1: none), and the first frame still to come.
  std::vector<double> frameTimes;
  std::vector<int32_t> lastLeaf;
  size_t firstFrame = 0;
  size_t changing = 0, unreachable = 0;  // samples of B xor A, and those the front never reaches
  // The times by which the front is within `tolerance` and within `finish` of S_B at every reached
  // sample (by the exponential law beyond the sample), and the samples farther than `tolerance` from S_B
  // that it never reaches, with the largest |f_B| among them (voxels).
  double endTime = 0, finishTime = 0;
  size_t stuck = 0;
  double stuckDepth = 0;
};

// The symmetric difference of a frame and B, by samples, and M (sum of |f_B| over them).
struct FrameCounts {
  int64_t differ = 0;
  double weighted = 0;
};

// Solves |grad T| |f_B| = 1 from S_A by fast marching (first-order upwind), through the samples where
// A and B disagree. `region` (optional, same lattice): only samples with region < 0 may change.
// `tolerance` and `finish` (world units) set endTime and finishTime. Releases the target's band (see
// TargetField::releaseBand).
ArrivalSolution solveArrival(const SdfGrid& a, TargetField& target, const SdfGrid* region, double tolerance,
                             double finish);

// The frame at pseudo-time t as a (not yet re-initialised) field on A's lattice; `counts` (optional)
// receives its difference to B. Only blocks where the frame is not a whole tile are computed.
SdfGrid arrivalFrame(const SdfGrid& a, const TargetField& target, const ArrivalSolution& sol, double t,
                     FrameCounts* counts = nullptr);

// Gives the memory of the codes of blocks that are a whole tile at every frame time from times[from] on
// back to the system (whole pages of them): the front passes most blocks between two frames, and at fine
// lattices most of the changing volume is behind it after a few frames. For frames cut in order of time;
// arrivalFrame then refuses other times.
void releaseSettledCodes(ArrivalSolution& sol, const std::vector<double>& times, size_t from);
// The same for A's leaves (read by frames through the same blocks), after releaseSettledCodes and once
// A itself (frame 0) is done with: `a` is then only good for frames at the remaining times.
void releaseSettledLeaves(const ArrivalSolution& sol, SdfGrid& a);

// The arrival times of the samples reached by tEnd, at the ranks (1-based, ascending order of T) that
// ranksFor gives for their count. Exact order statistics, from a histogram and the values of the bins
// that hold the ranks, so that no list of all times is built.
std::vector<double> arrivalTimesAtRanks(const SdfGrid& a, const ArrivalSolution& sol, double tEnd,
                                        const std::function<std::vector<size_t>(size_t count)>& ranksFor);

}  // namespace lm::detail
