// Arrival frames: each frame of the arrival engine cut from the solved codes in closed form, only in the
// blocks the front is passing at that time, and the codes and A's leaves given back as the frames pass.
#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>

#include "arrival_frame_value.h"
#include "levelmorph/error.h"
#include "morph_arrival.h"

namespace lm::detail {

namespace {

// Block n of the frame at time t into v (512 values), with its samples that differ from B and their
// summed |f_B|. Built for AVX2 too (picked at load time where the processor has it): the branch-free
// frame formula takes a third of the instructions with 8 lanes and blends. The same operations in the
// same order per sample, so both builds give the same values.
[[gnu::target_clones("avx2", "default")]] void blockValues(const SdfGrid& a, const TargetField& target,
                                                           const ArrivalSolution& sol, size_t n, const FrameTime& ft,
                                                           float* v, int64_t& differ, double& weighted) {
  const int64_t l = sol.blocks[n];
  const int32_t from = a.slotLinear(l);
  const float bg = a.background();
  const float* vA = from >= 0 ? a.leaf(from).v : v;  // a tile's values are filled into v and read in place
  if (from < 0) std::fill(v, v + kBlockVoxels, from == SdfGrid::kInsideTile ? -bg : bg);
  float scratch[kBlockVoxels];
  const float* fb = target.block(l, scratch);
  const uint16_t* c = sol.code[n].data();
  const BlockScale& s = sol.scale[n];
  const float ahead0 = ft.ahead(s.base[0]), ahead1 = ft.ahead(s.base[1]), delta = s.delta, decay = ft.decay;
#pragma omp simd
  for (int q = 0; q < kBlockVoxels; ++q) v[q] = frameValue(c[q], vA[q], fb[q], ahead0, ahead1, delta, decay, bg);
  int64_t count = 0;
  double sum = 0;  // the order of this sum is fixed by the code, not by the thread count
  if (!sol.region) {
    // The count vectorises; the sum of |f_B| stays in sample order, so that M does not depend on the
    // vector width either, and is skipped where nothing differs (most blocks).
    int32_t n32 = 0;
#pragma omp simd reduction(+ : n32)
    for (int q = 0; q < kBlockVoxels; ++q) n32 += int32_t(v[q] < 0) ^ int32_t(fb[q] < 0);
    count = n32;
    for (int q = 0; q < kBlockVoxels && n32 > 0; ++q)
      if ((v[q] < 0) != (fb[q] < 0)) sum += std::fabs(double(fb[q]));
  } else {
    const Coord bc = a.blockCoord(l);
    for (int q = 0; q < kBlockVoxels; ++q) {
      const bool d = (v[q] < 0) != (fb[q] < 0) && inRegion(sol.region, bc, q);
      count += d;
      sum += d ? std::fabs(double(fb[q])) : 0.0;
    }
  }
  differ = count;
  weighted = sum;
}

}  // namespace

SdfGrid arrivalFrame(const SdfGrid& a, const TargetField& target, const ArrivalSolution& sol, double t,
                     FrameCounts* counts) {
  if (!sol.frameTimes.empty() &&
      std::find(sol.frameTimes.begin() + long(sol.firstFrame), sol.frameTimes.end(), t) == sol.frameTimes.end())
    throw Error("morph", "internal: a frame at a time other than those its codes were kept for");
  // Per solved block: 1 outside tile, 2 inside tile, 0 computed.
  const size_t nb = sol.blocks.size();
  std::vector<uint8_t> tile(nb, 0);
  for (size_t n = 0; n < nb; ++n) {
    const BlockCut& c = sol.cut[n];
    tile[n] = c.outLo <= t && t <= c.outHi ? 1 : (c.inLo <= t && t <= c.inHi ? 2 : 0);
  }
  // Built from A's block table: the candidate leaves are computed once, straight into the frame's leaf
  // array, and those that come out as tiles (beyond this frame's band) are squeezed out in place.
  SdfGrid f(a.origin(), a.voxelSize(), a.blockDims(), a.bandwidth());
  std::vector<int64_t> leaves;
  for (int64_t l = 0; l < int64_t(a.blockCount()); ++l) {
    const int32_t n = sol.index[size_t(l)], slot = a.slotLinear(l);
    const uint8_t kind = n >= 0 ? tile[size_t(n)] : (slot >= 0 ? 0 : (slot == SdfGrid::kInsideTile ? 2 : 1));
    if (kind == 0)
      leaves.push_back(l);
    else if (kind == 2)
      f.setTile(f.blockCoord(l), true);
  }
  LeafArray values = newLeafArray(leaves.size());
  std::vector<uint8_t> tileOf(leaves.size());  // 0 leaf, 1 outside tile, 2 inside tile
  std::vector<int64_t> differ(nb, 0);
  std::vector<double> weighted(nb, 0.0);
  const FrameTime ft(t);
  const float bg = a.background();
#pragma omp parallel for schedule(dynamic, 16)
  for (int64_t s = 0; s < int64_t(leaves.size()); ++s) {
    const int64_t l = leaves[size_t(s)];
    const int32_t n = sol.index[size_t(l)];
    float* v = values[size_t(s)].v;
    if (n < 0) {  // A's leaf outside the changing region
      std::copy(a.leaf(a.slotLinear(l)).v, a.leaf(a.slotLinear(l)).v + kBlockVoxels, v);
    } else {
      blockValues(a, target, sol, size_t(n), ft, v, differ[size_t(n)], weighted[size_t(n)]);
    }
    float lo = v[0], hi = v[0];
#pragma omp simd reduction(min : lo) reduction(max : hi)
    for (int q = 0; q < kBlockVoxels; ++q) {
      const float x = v[q];  // value selects, which vectorise (std::min selects references)
      lo = x < lo ? x : lo;
      hi = x > hi ? x : hi;
    }
    tileOf[size_t(s)] = lo >= bg ? 1 : (hi <= -bg ? 2 : 0);
  }
  for (size_t n = 0; n < nb; ++n)  // a tile block: everything on its side differs from B on the other
    if (tile[n] != 0) {
      differ[n] = tile[n] == 1 ? sol.cut[n].inB : sol.cut[n].outB;
      weighted[n] = tile[n] == 1 ? sol.cut[n].wInB : sol.cut[n].wOutB;
    }
  if (counts) {  // summed in block order: the same for any thread count
    *counts = {};
    for (size_t n = 0; n < nb; ++n) {
      counts->differ += differ[n];
      counts->weighted += weighted[n];
    }
  }
  size_t kept = 0;
  for (size_t s = 0; s < leaves.size(); ++s) {
    if (tileOf[s] != 0) {
      if (tileOf[s] == 2) f.setTile(f.blockCoord(leaves[s]), true);
      continue;
    }
    if (kept != s) values[kept] = values[s];
    leaves[kept++] = leaves[s];
  }
  leaves.resize(kept);
  values.resize(kept);
  releaseUnusedCapacity(values);  // the candidates that came out as tiles
  f.adoptLeaves(std::move(leaves), std::move(values));
  return f;
}

// Gives back the pages of an array of `count` items of `size` bytes that hold only items settled(i) says
// no later frame reads, one madvise per run of such pages; a page given back again costs nothing.
template <class Settled>
void releasePages(const void* data, size_t count, size_t size, const Settled& settled) {
#if defined(__linux__) && defined(MADV_DONTNEED)
  constexpr uintptr_t kPage = 4096;
  const uintptr_t base = uintptr_t(data), end = base + count * size;
  auto free = [&](uintptr_t page) {
    for (size_t i = (page - base) / size; i <= (page + kPage - 1 - base) / size; ++i)
      if (!settled(i)) return false;
    return true;
  };
  for (uintptr_t page = (base + kPage - 1) & ~(kPage - 1); page + kPage <= end;) {
    if (!free(page)) {
      page += kPage;
      continue;
    }
    uintptr_t to = page + kPage;
    while (to + kPage <= end && free(to)) to += kPage;
    (void)madvise(reinterpret_cast<void*>(page), to - page, MADV_DONTNEED);
    page = to;
  }
#else
  (void)data, (void)count, (void)size, (void)settled;
#endif
}

void releaseSettledCodes(ArrivalSolution& sol, const std::vector<double>& times, size_t from) {
  const size_t nb = sol.blocks.size();
  if (sol.frameTimes != times) {  // the last of these times at which each block is not a whole tile
    sol.frameTimes = times;
    sol.lastLeaf.assign(nb, -1);
#pragma omp parallel for schedule(static)
    for (int64_t n = 0; n < int64_t(nb); ++n) {
      const BlockCut& c = sol.cut[size_t(n)];
      for (size_t k = times.size(); k-- > 0;) {
        const double t = times[k];
        if (!((c.outLo <= t && t <= c.outHi) || (c.inLo <= t && t <= c.inHi))) {
          sol.lastLeaf[size_t(n)] = int32_t(k);
          break;
        }
      }
    }
  }
  sol.firstFrame = from;
  releasePages(sol.code.data(), nb, sizeof(CodeBlock), [&](size_t n) { return sol.lastLeaf[n] < int32_t(from); });
}

void releaseSettledLeaves(const ArrivalSolution& sol, SdfGrid& a) {
  if (a.leafCount() == 0) return;
  releasePages(&a.leaf(0), a.leafCount(), sizeof(Block), [&](size_t s) {
    const int32_t n = sol.index[size_t(a.leafLinear(int32_t(s)))];
    return n >= 0 && sol.lastLeaf[size_t(n)] < int32_t(sol.firstFrame);
  });
}

std::vector<double> arrivalTimesAtRanks(const SdfGrid& a, const ArrivalSolution& sol, double tEnd,
                                        const std::function<std::vector<size_t>(size_t count)>& ranksFor) {
  constexpr int kBins = 1 << 16;
  const double binsPerTime = tEnd > 0 ? kBins / tEnd : 0;
  // Calls fn(time) for every reached sample with T <= tEnd, block by block (in parallel).
  auto forEachTime = [&](auto&& fn) {
#pragma omp parallel for schedule(dynamic, 64)
    for (int64_t n = 0; n < int64_t(sol.blocks.size()); ++n) {
      const int32_t slot = a.slotLinear(sol.blocks[size_t(n)]);
      for (int q = 0; q < kBlockVoxels; ++q) {
        const uint16_t c = sol.code[size_t(n)][size_t(q)];
        if (c > kMaxCode) continue;  // only reached changing samples hold a time
        const double T = arrivalTime(c, sampleOf(a, slot, q) < 0, sol.scale[size_t(n)]);
        if (T <= tEnd) fn(T);
      }
    }
  };
  auto binOf = [&](double T) { return std::min(kBins - 1, int(std::max(0.0, T) * binsPerTime)); };
  std::vector<std::atomic<int64_t>> hist(kBins);
  forEachTime([&](double T) { hist[size_t(binOf(T))].fetch_add(1, std::memory_order_relaxed); });
  std::vector<int64_t> below(kBins + 1, 0);  // samples in the bins before each
  for (int b = 0; b < kBins; ++b) below[size_t(b) + 1] = below[size_t(b)] + hist[size_t(b)].load();
  const std::vector<size_t> ranks = ranksFor(size_t(below.back()));
  // The bins that hold the ranks, and their times, sorted (the order of collection does not matter).
  std::vector<int> binOfRank(ranks.size());
  std::vector<uint8_t> wanted(kBins, 0);
  for (size_t r = 0; r < ranks.size(); ++r) {
    if (ranks[r] < 1 || ranks[r] > size_t(below.back())) continue;
    binOfRank[r] = int(std::upper_bound(below.begin(), below.end(), int64_t(ranks[r]) - 1) - below.begin()) - 1;
    wanted[size_t(binOfRank[r])] = 1;
  }
  std::vector<std::vector<double>> values(kBins);
  std::mutex lock;
  forEachTime([&](double T) {
    const int b = binOf(T);
    if (!wanted[size_t(b)]) return;
    std::lock_guard<std::mutex> guard(lock);
    values[size_t(b)].push_back(T);
  });
  std::vector<double> out(ranks.size(), tEnd);
  for (size_t r = 0; r < ranks.size(); ++r) {
    if (ranks[r] < 1 || ranks[r] > size_t(below.back())) continue;
    std::vector<double>& v = values[size_t(binOfRank[r])];
    std::sort(v.begin(), v.end());
    out[r] = v[ranks[r] - 1 - size_t(below[size_t(binOfRank[r])])];
  }
  return out;
}

}  // namespace lm::detail
