// The target's full signed distance f_B on the morph lattice, the speed of Breen–Whitaker morphing
// (the seed's eq. 4). Unlike OpenVDB's LevelSetMorphing it is NOT clamped at the band edge: far from B
// the front moves with the true distance, so it approaches B exponentially and the intermediate shapes
// do not depend on the band width or the resolution.
//
// Values are computed per 8^3 block on request (ensure()), in parallel and deterministically, and cached:
//   - analytic solids: Solid::distance() (exact for primitives and rigid motions; a bound after CSG);
//   - meshes: the rasterised band where it holds the value, the exact BVH distance beyond it, with the
//     sign from the rasterised grid (robust winding-number classification).
#pragma once
#include <memory>
#include <vector>

#include "levelmorph/sdf_grid.h"
#include "levelmorph/solid.h"
#include "levelmorph/triangle_bvh.h"

namespace lm {

class TargetField {
 public:
  // Rasterises `target` onto the lattice of `lattice` (which must already cover it).
  TargetField(const Solid& target, const SdfGrid& lattice);

  // The narrow-band grid of the target (sign everywhere, exact values in the band).
  const SdfGrid& grid() const { return grid_; }
  // Computes the full distance for these blocks (linear indices) if not cached yet.
  void ensure(const std::vector<int64_t>& blocks);
  // Full signed distance at a sample (world units). The block must have been ensure()d.
  float at(const Coord& ijk) const {
    const Coord b{ijk.i >> kBlockLog2, ijk.j >> kBlockLog2, ijk.k >> kBlockLog2};
    constexpr int m = kBlockDim - 1;
    return cache_[size_t(grid_.blockLinear(b))]->v[localIndex(ijk.i & m, ijk.j & m, ijk.k & m)];
  }
  // The 512 values of an ensure()d block, or nullptr.
  const float* block(int64_t linear) const { return cache_[size_t(linear)] ? cache_[size_t(linear)]->v : nullptr; }
  size_t cachedBlocks() const;
  // max |f_B| over an ensure()d block (a bound for pruning searches).
  float blockMaxAbs(int64_t linear) const { return maxAbs_[size_t(linear)]; }

 private:
  void computeBlock(int64_t linear, float* out) const;
  Solid solid_;
  bool analytic_;
  SdfGrid grid_;
  TriangleBvh bvh_;  // meshes only
  std::vector<std::unique_ptr<Block>> cache_;
  std::vector<float> maxAbs_;  // per block, once cached
};

}  // namespace lm
