// SdfGrid: a sparse, blocked, narrow-band signed distance field on a uniform voxel lattice.
//
// Sign convention (used everywhere in levelmorph, as in OpenVDB and ParaView):
//   phi < 0 inside the solid, phi > 0 outside, phi = 0 on the surface; values in world units.
// (The seed paper uses the opposite sign; converters flip it at the boundary, never inside the core.)
//
// Layout. Samples sit at world positions origin + h * (i, j, k) for 0 <= i < voxelDims().i, etc.
// The index domain is split into 8^3-sample blocks. A dense top-level table (4 bytes per block, i.e. 1/128
// of a dense float grid) maps every block to either
//   - an allocated leaf of 512 floats (the block meets the narrow band), or
//   - a tile: the whole block is Outside (phi = +background) or Inside (phi = -background).
// Leaf values are clamped to [-background, +background], background = bandwidth * h. Memory therefore
// scales with the surface area; every point of the domain still has an inside/outside answer.
//
// Determinism: leaves are stored in the order of their block's linear index, so iterating slots is
// deterministic and independent of the thread count used to fill them.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "levelmorph/vec.h"

namespace lm {

inline constexpr int kBlockLog2 = 3;
inline constexpr int kBlockDim = 1 << kBlockLog2;  // 8 samples per block edge
inline constexpr int kBlockVoxels = kBlockDim * kBlockDim * kBlockDim;
inline constexpr float kDefaultBandwidth = 3.0f;  // narrow-band half-width in voxels
inline constexpr int kDefaultResolution = 100;    // voxels across the bounding box (the seed's 1/100)

/// @brief Voxel index inside a block, x fastest.
/// @param x, y, z  local coordinates, each in [0, kBlockDim)
inline constexpr int localIndex(int x, int y, int z) { return (z * kBlockDim + y) * kBlockDim + x; }

/// @brief The paper's spatial occupancy of a cell (the cube between 8 samples).
enum class Occupancy : uint8_t { Vacant, Occupied, Cut };

/// @brief The samples of one 8^3 block, x fastest (see localIndex()).
struct Block {
  float v[kBlockVoxels];
};

/// @brief An allocator whose value-less construct() leaves the object default-initialised, i.e. a Block's
/// samples unwritten: leaf arrays are always filled right after they are sized, and zeroing hundreds of
/// megabytes first is pure cost (and page faults).
template <class T>
struct UninitialisedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitialisedAllocator<U>;
  };
  UninitialisedAllocator() = default;
  template <class U>
  UninitialisedAllocator(const UninitialisedAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
using LeafArray = std::vector<Block, UninitialisedAllocator<Block>>;

/// @brief n leaves, not initialised, on huge pages where Linux offers them: for a leaf array about to be
/// written in full (a fresh array of small pages costs one page fault per 4 KiB on first touch).
/// @param n  the number of leaves (the array's size)
LeafArray newLeafArray(size_t n);

/// @brief Installed physical memory, in bytes.
/// @return 0 when unknown
size_t physicalMemoryBytes();
/// @brief Hint for a large array about to be written in full: transparent huge pages and one pre-fault
/// call where Linux offers them (far fewer page faults on virtual machines). Failure is ignored.
/// @param p      start of the array
/// @param bytes  its size in bytes
void adviseHugePages(void* p, size_t bytes);
/// @brief Gives the pages of a leaf array's unused capacity (beyond its size) back to the system, without
/// moving its leaves: for an array that was sized for the most leaves it could hold and then squeezed.
void releaseUnusedCapacity(LeafArray& leaves);
/// @brief Checks that an allocation of `bytes` would fit in `limit` (when it is > 0) and in 80% of
/// physical memory (no check of that when the physical memory is unknown).
/// @param bytes   the planned allocation
/// @param source  what to name in the error
/// @param what    what needs the memory, for the message
/// @param limit   bytes allowed; 0: no limit but the machine's
/// @throw lm::Error(source, ...) when `bytes` is more than either
void requireMemory(double bytes, const std::string& source, const std::string& what, double limit = 0);

/// @brief A sparse, blocked, narrow-band signed distance field (see the top of this file).
class SdfGrid {
 public:
  static constexpr int32_t kOutsideTile = -1;
  static constexpr int32_t kInsideTile = -2;

  SdfGrid() = default;
  /// @brief A grid with every block an Outside tile.
  /// @param origin     world position of sample (0,0,0)
  /// @param h          voxel size (> 0)
  /// @param blocks     domain size in blocks
  /// @param bandwidth  narrow-band half-width in voxels (>= 1)
  /// @throw lm::Error when h is not a positive finite number, bandwidth < 1, a block count is not
  /// positive, or the block table would exceed 4 GiB
  SdfGrid(const Vec3& origin, double h, const Coord& blocks, float bandwidth = kDefaultBandwidth);

  /// @brief A grid whose domain covers `box` padded by (bandwidth + 1) voxels on every side, the sample
  /// lattice centred on the box (moved half a voxel on an axis where the box's faces would lie within a
  /// quarter voxel of samples), or, given an anchor, holding the anchor as a sample.
  /// @param box        the world box to cover
  /// @param h          voxel size (> 0)
  /// @param bandwidth  narrow-band half-width in voxels
  /// @param anchor     a world point the lattice must sample (none: centred on the box)
  /// @throw lm::Error when `box` is empty, h is not a positive finite number, the anchor is not finite,
  /// an axis would need more than 2^20 blocks, or as the constructor does
  static SdfGrid covering(const BBox& box, double h, float bandwidth = kDefaultBandwidth,
                          const std::optional<Vec3>& anchor = std::nullopt);
  /// @brief The voxel size that puts `n` voxels across the largest extent of `box` (the seed's default
  /// n = 100).
  /// @throw lm::Error when n < 2, or `box` is empty, degenerate or not finite
  static double voxelSizeFor(const BBox& box, int n);

  // --- geometry of the lattice ---
  double voxelSize() const { return h_; }
  const Vec3& origin() const { return origin_; }
  float bandwidth() const { return bandwidth_; }
  float background() const { return background_; }
  const Coord& blockDims() const { return blocks_; }
  Coord voxelDims() const { return {blocks_.i * kBlockDim, blocks_.j * kBlockDim, blocks_.k * kBlockDim}; }
  Vec3 worldOf(const Coord& ijk) const { return origin_ + Vec3{double(ijk.i), double(ijk.j), double(ijk.k)} * h_; }
  Vec3 worldOf(const Vec3& indexPos) const { return origin_ + indexPos * h_; }
  Vec3 indexOf(const Vec3& world) const { return (world - origin_) / h_; }
  BBox worldBounds() const;  // the box spanned by all samples
  bool inDomain(const Coord& ijk) const {
    Coord d = voxelDims();
    return ijk.i >= 0 && ijk.j >= 0 && ijk.k >= 0 && ijk.i < d.i && ijk.j < d.j && ijk.k < d.k;
  }

  // --- blocks ---
  size_t blockCount() const { return top_.size(); }
  int64_t blockLinear(const Coord& b) const { return (int64_t(b.k) * blocks_.j + b.j) * blocks_.i + b.i; }
  Coord blockCoord(int64_t linear) const;
  /// @brief Slot of a block: >= 0 for a leaf, kOutsideTile or kInsideTile for a tile.
  int32_t slot(const Coord& b) const { return top_[size_t(blockLinear(b))]; }
  int32_t slotLinear(int64_t linear) const { return top_[size_t(linear)]; }
  size_t leafCount() const { return leaves_.size(); }
  Block& leaf(int32_t s) { return leaves_[size_t(s)]; }
  const Block& leaf(int32_t s) const { return leaves_[size_t(s)]; }
  Coord leafBlock(int32_t s) const { return blockCoord(leafLinear_[size_t(s)]); }
  int64_t leafLinear(int32_t s) const { return leafLinear_[size_t(s)]; }

  /// @brief Sets a block to a tile (drops its leaf, if any, on the next compact()).
  /// @param b       the block
  /// @param inside  true: an Inside tile (-background); false: Outside (+background)
  void setTile(const Coord& b, bool inside);
  /// @brief Replaces all leaves at once: each new leaf is filled with the value of the tile it replaces
  /// (or keeps its old values if it was a leaf). Tiles elsewhere are kept.
  /// Single-threaded; the caller then fills the leaves in parallel.
  /// @param linear  the blocks to hold leaves, by linear index, sorted ascending
  /// @throw lm::Error when `linear` is not sorted and unique
  void setLeaves(const std::vector<int64_t>& linear);
  /// @brief Turns leaves whose samples all lie beyond the band on one side into tiles. Keeps slot order
  /// sorted.
  void compact();
  /// @brief Takes `leaves` (already filled) as the grid's leaves, in place of its current leaves; blocks
  /// not listed become tiles of their first sample's sign, as in setLeaves. For builders that compute
  /// every value themselves: nothing is filled twice.
  /// @param linear  the block of each leaf, by linear index, sorted ascending, one per leaf
  /// @param leaves  the filled leaves, in the order of `linear`
  /// @throw lm::Error when the two sizes differ, or `linear` is not sorted, unique and inside the grid
  void adoptLeaves(std::vector<int64_t> linear, LeafArray leaves);

  // --- sample access (any ijk; outside the domain reads as +background) ---
  /// @brief The sample at ijk (+background outside the domain).
  float value(const Coord& ijk) const;
  /// @brief True when the sample at ijk is negative.
  bool inside(const Coord& ijk) const { return value(ijk) < 0.0f; }
  /// @brief Trilinear interpolation at a world position (clamped to the domain).
  float sample(const Vec3& world) const;
  /// @brief Occupancy of the cell whose lowest corner is sample ijk.
  Occupancy cellOccupancy(const Coord& ijk) const;

  // --- statistics ---
  /// @brief Bytes held by the block table, leaves and leaf index.
  size_t memoryBytes() const;
  /// @brief The number of blocks that are Inside tiles.
  size_t insideTileCount() const;

 private:
  Vec3 origin_{};
  double h_ = 1.0;
  float bandwidth_ = kDefaultBandwidth;
  float background_ = kDefaultBandwidth;
  Coord blocks_{0, 0, 0};
  std::vector<int32_t> top_;         // [blockCount] slot or tile code
  LeafArray leaves_;                 // [leafCount]
  std::vector<int64_t> leafLinear_;  // [leafCount] block linear index of each leaf, ascending
};

}  // namespace lm
