#include "levelmorph/sdf_grid.h"

#include <omp.h>
#include <unistd.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "levelmorph/error.h"

namespace lm {

namespace {
// 4 GiB of block table is ~ 1e9 blocks, i.e. > 8000^3 voxels: far past what the narrow band could hold.
constexpr double kMaxTopBytes = 4.0 * 1024 * 1024 * 1024;

// Below this many leaves the parallel loops run on the calling thread only.
constexpr int64_t kParallelLeaves = 4096;
}  // namespace

LeafArray newLeafArray(size_t n) {
  LeafArray v;
  v.reserve(n);
  adviseHugePages(v.data(), n * sizeof(Block));
  v.resize(n);
  return v;
}

// Leaf arrays are large and written in full right after allocation. Where the system offers transparent
// huge pages on request (Linux, THP "madvise" mode), ask for them: one page fault per 2 MiB instead of per
// 4 KiB, which on virtual machines is most of the cost of a fresh leaf array. A hint only; failure is fine.
void adviseHugePages(void* p, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t(2) << 20;
  const uintptr_t lo = (uintptr_t(p) + kHuge - 1) & ~(kHuge - 1), hi = (uintptr_t(p) + bytes) & ~(kHuge - 1);
  if (hi > lo) (void)madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#if defined(MADV_POPULATE_WRITE)
  // Fault the whole range in with one call (Linux >= 5.14) instead of one exception per page.
  constexpr uintptr_t kPage = 4096;
  const uintptr_t plo = (uintptr_t(p) + kPage - 1) & ~(kPage - 1), phi = (uintptr_t(p) + bytes) & ~(kPage - 1);
  if (phi > plo) (void)madvise(reinterpret_cast<void*>(plo), phi - plo, MADV_POPULATE_WRITE);
#endif
#else
  (void)p, (void)bytes;
#endif
}

void releaseUnusedCapacity(LeafArray& leaves) {
#if defined(__linux__) && defined(MADV_DONTNEED)
  constexpr uintptr_t kPage = 4096;
  const uintptr_t base = uintptr_t(leaves.data());
  const uintptr_t lo = (base + leaves.size() * sizeof(Block) + kPage - 1) & ~(kPage - 1);
  const uintptr_t hi = (base + leaves.capacity() * sizeof(Block)) & ~(kPage - 1);
  if (hi > lo) (void)madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_DONTNEED);
#else
  (void)leaves;
#endif
}

size_t physicalMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? size_t(pages) * size_t(page) : 0;
}

void requireMemory(double bytes, const std::string& source, const std::string& what, double limit) {
  char msg[256];
  if (limit > 0) {
    if (bytes > limit) {
      std::snprintf(msg, sizeof msg,
                    "%s needs about %.3g MiB, more than the %.3g MiB this run allows; use a coarser "
                    "resolution or voxel size",
                    what.c_str(), bytes / (1 << 20), limit / (1 << 20));
      throw Error(source, msg);
    }
  }
  const double have = double(physicalMemoryBytes());
  if (have > 0 && bytes > 0.8 * have) {
    std::snprintf(
        msg, sizeof msg,
        "%s needs about %.1f GiB, more than the %.1f GiB this machine has; use a coarser resolution or voxel size",
        what.c_str(), bytes / (1 << 30), have / (1 << 30));
    throw Error(source, msg);
  }
}

SdfGrid::SdfGrid(const Vec3& origin, double h, const Coord& blocks, float bandwidth)
    : origin_(origin), h_(h), bandwidth_(bandwidth), background_(float(bandwidth * h)), blocks_(blocks) {
  if (!(h > 0) || !std::isfinite(h)) throw Error("voxel size", "must be a positive finite number");
  if (!(bandwidth >= 1.0f)) throw Error("bandwidth", "must be at least 1 voxel");
  if (blocks.i <= 0 || blocks.j <= 0 || blocks.k <= 0) throw Error("grid", "domain has no blocks");
  // The top-level table is the only part that scales with volume; refuse sizes that cannot fit.
  const double topBytes = double(blocks.i) * double(blocks.j) * double(blocks.k) * sizeof(int32_t);
  if (topBytes > kMaxTopBytes)
    throw Error("resolution", "a grid of " + std::to_string(blocks.i * kBlockDim) + "x" +
                                  std::to_string(blocks.j * kBlockDim) + "x" + std::to_string(blocks.k * kBlockDim) +
                                  " voxels exceeds the memory limit; use a coarser resolution or voxel size");
  top_.assign(size_t(blocks.i) * size_t(blocks.j) * size_t(blocks.k), kOutsideTile);
}

double SdfGrid::voxelSizeFor(const BBox& box, int n) {
  if (n < 2) throw Error("resolution", "resolution must be at least 2 voxels across the bounding box");
  if (box.empty() || !(box.maxExtent() > 0) || !std::isfinite(box.maxExtent()))
    throw Error("geometry", "bounding box is empty or degenerate; nothing to rasterise");
  return box.maxExtent() / n;
}

SdfGrid SdfGrid::covering(const BBox& box, double h, float bandwidth, const std::optional<Vec3>& anchor) {
  if (box.empty()) throw Error("geometry", "bounding box is empty; nothing to rasterise");
  if (!(h > 0) || !std::isfinite(h)) throw Error("voxel", "voxel size must be a positive finite number");
  if (anchor && !(std::isfinite(anchor->x) && std::isfinite(anchor->y) && std::isfinite(anchor->z)))
    throw Error("anchor", "the lattice anchor must be a finite point");
  const BBox b = box.padded((bandwidth + 1.0) * h);
  // Anchored, the first sample moves down onto the anchor's lattice (origin = anchor + h k), so a shape
  // moved by a fraction of a voxel is sampled anew; whole blocks then reach the padded box's far side.
  Vec3 first = b.lo;
  if (anchor)
    for (int a = 0; a < 3; ++a) first[a] = (*anchor)[a] + h * std::floor((b.lo[a] - (*anchor)[a]) / h);
  Coord nb;
  for (int a = 0; a < 3; ++a) {
    const double samples = std::ceil((b.hi[a] - first[a]) / h) + 1;
    const double blocks = std::ceil(samples / kBlockDim);
    if (blocks > double(1 << 20))
      throw Error("resolution",
                  "grid would exceed 8 million voxels along one axis; use a coarser resolution or voxel size");
    nb[a] = int32_t(blocks);
  }
  if (anchor) return SdfGrid(first, h, nb, bandwidth);
  // Unanchored, the sample lattice is centred on the box so the padding is symmetric, and then moved half a
  // voxel on any axis where that would put the box's faces within a quarter voxel of samples. A face on the
  // samples has phi exactly 0 there, which marching cubes counts as outside, so every convex edge along it
  // loses a voxel-wide chamfer: a unit cube at an odd --res had area 5.929 against 5.965 at an even one, and
  // read Cd 3 % lower on the default drag mesh (docs/FLOW.md, "Repeatability").
  Vec3 origin =
      b.center() - Vec3{(nb.i * kBlockDim - 1) * h, (nb.j * kBlockDim - 1) * h, (nb.k * kBlockDim - 1) * h} * 0.5;
  for (int a = 0; a < 3; ++a) {
    const double t = (box.lo[a] - origin[a]) / h;
    if (std::fabs(t - std::round(t)) >= 0.25) continue;
    origin[a] -= 0.5 * h;
    // The far side lost half a voxel of its margin: one more block where it no longer covers the padding.
    if (origin[a] + (nb[a] * kBlockDim - 1) * h < b.hi[a]) nb[a] += 1;
  }
  return SdfGrid(origin, h, nb, bandwidth);
}

BBox SdfGrid::worldBounds() const {
  Coord d = voxelDims();
  return {origin_, worldOf(Coord{d.i - 1, d.j - 1, d.k - 1})};
}

Coord SdfGrid::blockCoord(int64_t linear) const {
  int64_t i = linear % blocks_.i;
  int64_t rest = linear / blocks_.i;
  return {int32_t(i), int32_t(rest % blocks_.j), int32_t(rest / blocks_.j)};
}

void SdfGrid::setTile(const Coord& b, bool inside) {
  top_[size_t(blockLinear(b))] = inside ? kInsideTile : kOutsideTile;
}

void SdfGrid::setLeaves(const std::vector<int64_t>& linear) {
  for (size_t n = 1; n < linear.size(); ++n)
    if (linear[n] <= linear[n - 1]) throw Error("SdfGrid::setLeaves", "block list must be sorted and unique");
  const int64_t count = int64_t(linear.size());
  LeafArray leaves = newLeafArray(linear.size());
  const float bg = background_;
#pragma omp parallel for schedule(static) if (count > kParallelLeaves)
  for (int64_t n = 0; n < count; ++n) {
    const int32_t old = top_[size_t(linear[size_t(n)])];
    if (old >= 0) {
      leaves[size_t(n)] = leaves_[size_t(old)];
    } else {
      std::fill(std::begin(leaves[size_t(n)].v), std::end(leaves[size_t(n)].v), old == kInsideTile ? -bg : bg);
    }
  }
  // Leaves that are dropped become tiles of their dominant sign (the sign of their first sample).
  for (size_t s = 0; s < leafLinear_.size(); ++s) {
    if (top_[size_t(leafLinear_[s])] == int32_t(s))
      top_[size_t(leafLinear_[s])] = leaves_[s].v[0] < 0 ? kInsideTile : kOutsideTile;
  }
  leaves_ = std::move(leaves);
  leafLinear_ = linear;
  for (size_t n = 0; n < linear.size(); ++n) top_[size_t(linear[n])] = int32_t(n);
}

void SdfGrid::adoptLeaves(std::vector<int64_t> linear, LeafArray leaves) {
  if (linear.size() != leaves.size()) throw Error("SdfGrid::adoptLeaves", "one block index per leaf is needed");
  for (size_t n = 0; n < linear.size(); ++n)
    if ((n > 0 && linear[n] <= linear[n - 1]) || linear[n] < 0 || linear[n] >= int64_t(top_.size()))
      throw Error("SdfGrid::adoptLeaves", "block list must be sorted, unique and inside the grid");
  for (size_t s = 0; s < leafLinear_.size(); ++s)
    if (top_[size_t(leafLinear_[s])] == int32_t(s))
      top_[size_t(leafLinear_[s])] = leaves_[s].v[0] < 0 ? kInsideTile : kOutsideTile;
  leaves_ = std::move(leaves);
  leafLinear_ = std::move(linear);
  for (size_t n = 0; n < leafLinear_.size(); ++n) top_[size_t(leafLinear_[n])] = int32_t(n);
}

// In place: kept leaves move down (slot order stays sorted), so no new leaf array is allocated unless
// the dropped ones were a large share of it.
void SdfGrid::compact() {
  const int64_t count = int64_t(leaves_.size());
  std::vector<uint8_t> state(static_cast<size_t>(count));  // 0 keep, 1 all Outside, 2 all Inside
#pragma omp parallel for schedule(static) if (count > kParallelLeaves)
  for (int64_t s = 0; s < count; ++s) {
    const float* v = leaves_[size_t(s)].v;
    bool allOut = true, allIn = true;
    for (int n = 0; n < kBlockVoxels; ++n) {
      allOut &= v[n] >= background_;
      allIn &= v[n] <= -background_;
    }
    state[size_t(s)] = allIn ? 2 : (allOut ? 1 : 0);
  }
  if (std::count(state.begin(), state.end(), uint8_t(0)) == count) return;
  size_t w = 0;
  for (size_t s = 0; s < size_t(count); ++s) {
    const int64_t lin = leafLinear_[s];
    if (state[s] != 0) {
      top_[size_t(lin)] = state[s] == 2 ? kInsideTile : kOutsideTile;
      continue;
    }
    const int32_t cur = top_[size_t(lin)];
    if (cur < 0) {
      // Set to a tile since (setTile): the block stays a leaf, refilled with the tile's value.
      std::fill(std::begin(leaves_[w].v), std::end(leaves_[w].v), cur == kInsideTile ? -background_ : background_);
    } else if (w != s) {
      std::memcpy(leaves_[w].v, leaves_[s].v, sizeof(Block));
    }
    leafLinear_[w] = lin;
    top_[size_t(lin)] = int32_t(w);
    ++w;
  }
  leaves_.resize(w);
  leafLinear_.resize(w);
  if (leaves_.capacity() - w > w / 8 + 16) {  // give back a large share of dropped leaves
    LeafArray fit = newLeafArray(w);
    std::memcpy(static_cast<void*>(fit.data()), leaves_.data(), w * sizeof(Block));
    leaves_ = std::move(fit);
    leafLinear_.shrink_to_fit();
  }
}

float SdfGrid::value(const Coord& ijk) const {
  if (!inDomain(ijk)) return background_;
  Coord b{ijk.i >> kBlockLog2, ijk.j >> kBlockLog2, ijk.k >> kBlockLog2};
  int32_t s = slot(b);
  if (s == kOutsideTile) return background_;
  if (s == kInsideTile) return -background_;
  constexpr int m = kBlockDim - 1;
  return leaves_[size_t(s)].v[localIndex(ijk.i & m, ijk.j & m, ijk.k & m)];
}

float SdfGrid::sample(const Vec3& world) const {
  Vec3 p = indexOf(world);
  Coord d = voxelDims();
  for (int a = 0; a < 3; ++a) p[a] = std::clamp(p[a], 0.0, double(d[a] - 1));
  Coord c{int32_t(std::floor(p.x)), int32_t(std::floor(p.y)), int32_t(std::floor(p.z))};
  for (int a = 0; a < 3; ++a) c[a] = std::min(c[a], d[a] - 2 < 0 ? 0 : d[a] - 2);
  double fx = p.x - c.i, fy = p.y - c.j, fz = p.z - c.k;
  double r = 0;
  for (int n = 0; n < 8; ++n) {
    int dx = n & 1, dy = (n >> 1) & 1, dz = (n >> 2) & 1;
    double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz);
    r += w * value(c + Coord{dx, dy, dz});
  }
  return float(r);
}

Occupancy SdfGrid::cellOccupancy(const Coord& ijk) const {
  int in = 0;
  for (int n = 0; n < 8; ++n) in += inside(ijk + Coord{n & 1, (n >> 1) & 1, (n >> 2) & 1});
  return in == 0 ? Occupancy::Vacant : (in == 8 ? Occupancy::Occupied : Occupancy::Cut);
}

size_t SdfGrid::memoryBytes() const {
  return top_.capacity() * sizeof(int32_t) + leaves_.capacity() * sizeof(Block) +
         leafLinear_.capacity() * sizeof(int64_t);
}

size_t SdfGrid::insideTileCount() const { return size_t(std::count(top_.begin(), top_.end(), kInsideTile)); }

}  // namespace lm
