// The arrival-time engine of the morph (see morph.h). Internal to lm_levelset.
#pragma once
#include <array>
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
  std::vector<int64_t> blocks;  // blocks where A and B may differ (+ 1-block margin), sorted
  std::vector<int32_t> index;   // [grid blockCount] position in `blocks`, or -1
  LeafArray time;               // arrival time per sample; +inf: never (or fixed)
  std::vector<std::array<uint8_t, kBlockVoxels>, UninitialisedAllocator<std::array<uint8_t, kBlockVoxels>>>
      cls;                          // SampleClass per sample
  const SdfGrid* region = nullptr;  // the morph region: samples outside it are not measured
  std::vector<BlockCut> cut;        // per block
  // Blocks whose samples never change side and that are not whole tiles: their values, computed once.
  std::vector<int32_t> constSlot;  // per block: index below, or -1
  std::vector<Block> constValues;
  std::vector<int64_t> constDiffer;
  std::vector<double> constWeighted;
  size_t changing = 0, unreachable = 0;  // samples of B xor A, and those the front never reaches
};

// The symmetric difference of a frame and B, by samples, and M (sum of |f_B| over them).
struct FrameCounts {
  int64_t differ = 0;
  double weighted = 0;
};

// Solves |grad T| |f_B| = 1 from S_A by fast marching (first-order upwind), through the samples where
// A and B disagree. `region` (optional, same lattice): only samples with region < 0 may change.
ArrivalSolution solveArrival(const SdfGrid& a, TargetField& target, const SdfGrid* region);

// Fills sol.cut from the solved times.
void cutBlocks(const SdfGrid& a, const TargetField& target, ArrivalSolution& sol);

// The frame at pseudo-time t as a (not yet re-initialised) field on A's lattice; `counts` (optional)
// receives its difference to B. Only blocks where the frame is not a whole tile are computed.
SdfGrid arrivalFrame(const SdfGrid& a, const TargetField& target, const ArrivalSolution& sol, double t,
                     FrameCounts* counts = nullptr);

}  // namespace lm::detail
