// Per-frame measures of how far a morph frame is from the target (internal to lm_levelset).
#pragma once
#include "levelmorph/morph.h"
#include "levelmorph/target_field.h"

namespace lm::detail {

// Fills record.symmetricDifference (|T xor B| by sample count * h^3), record.similarity
// (M = integral over T xor B of |f_B|, see docs/ALGORITHMS.md) and record.maxDistanceVoxels (max |f_B|
// over the zero crossings of the frame on lattice edges, which are the marching-cubes vertices).
// With a region (same lattice), only samples inside it count: the rest of A is kept by design.
// `blocks` (optional): the blocks where frame and target may differ, when already known (and the
// target's band has been released).
void measureFrame(const SdfGrid& frame, TargetField& target, FrameRecord& record, const SdfGrid* region = nullptr,
                  const std::vector<int64_t>* blocks = nullptr);

// Max |f_B| over the zero crossings of `frame` on lattice edges that start in `blocks`, in voxels.
double crossingDistance(const SdfGrid& frame, TargetField& target, const std::vector<int64_t>& blocks,
                        const SdfGrid* region = nullptr);

// The samples of the target farther than `tolerance` voxels from S_B that `frame` has on the other side
// (inside the region, if any), and the largest |f_B| among them in voxels.
struct Missed {
  size_t count = 0;
  double depth = 0;
};
Missed missedSamples(const SdfGrid& frame, TargetField& target, double tolerance, const SdfGrid* region = nullptr);

// Blocks whose samples or +x/+y/+z lattice edges can hold a zero crossing (leaves, and tiles next to a
// leaf or a tile of the other sign).
std::vector<int64_t> crossingBlocks(const SdfGrid& g);

// Blocks where frame and target may differ (leaves of either, or tiles of different sign).
std::vector<int64_t> differingBlocks(const SdfGrid& frame, const SdfGrid& target);

}  // namespace lm::detail
