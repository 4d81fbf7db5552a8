#include "morph_metrics.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "levelmorph/block_halo.h"

namespace lm::detail {

std::vector<int64_t> differingBlocks(const SdfGrid& f, const SdfGrid& b) {
  std::vector<int64_t> out;
  for (int64_t l = 0; l < int64_t(f.blockCount()); ++l) {
    const int32_t sf = f.slotLinear(l), sb = b.slotLinear(l);
    if (sf >= 0 || sb >= 0 || sf != sb) out.push_back(l);
  }
  return out;
}

namespace {
// True when block b and its +x, +y, +z neighbours are tiles of one sign (or outside the domain).
bool tileOnly(const SdfGrid& g, const Coord& b) {
  const int32_t s = g.slot(b);
  if (s >= 0) return false;
  for (int a = 0; a < 3; ++a) {
    Coord n = b;
    n[a] += 1;
    if (n[a] < g.blockDims()[a] && g.slot(n) != s) return false;
  }
  return true;
}
// One block's samples as a dense pointer, or a tile's constant value.
struct BlockView {
  const float* v = nullptr;
  float tile = 0;
  bool inDomain = false;
  float at(int l) const { return v ? v[l] : tile; }
};

BlockView viewOf(const SdfGrid& g, const Coord& b) {
  BlockView w;
  const Coord nb = g.blockDims();
  if (b.i >= nb.i || b.j >= nb.j || b.k >= nb.k) return w;
  w.inDomain = true;
  const int32_t s = g.slot(b);
  if (s >= 0)
    w.v = g.leaf(s).v;
  else
    w.tile = s == SdfGrid::kInsideTile ? -g.background() : g.background();
  return w;
}

// Inside bits (value < 0) of the 8 samples of row (y, z), bit x.
uint32_t rowMask(const BlockView& w, int y, int z) {
  if (!w.v) return w.tile < 0 ? 0xFFu : 0u;
  const float* r = w.v + localIndex(0, y, z);
  uint32_t m = 0;
  for (int x = 0; x < kBlockDim; ++x) m |= uint32_t(r[x] < 0) << x;
  return m;
}

// rowMask of all 64 rows of a block, rows[z][y]: the 512 comparisons vectorise into bytes, and each
// row's 8 bytes (0 or 1) gather into bits x with one multiplication (byte i lands on bit 56 + i).
void blockRowMasks(const BlockView& w, uint32_t rows[kBlockDim][kBlockDim]) {
  if (!w.v) {
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y) rows[z][y] = w.tile < 0 ? 0xFFu : 0u;
    return;
  }
  alignas(8) uint8_t in[kBlockVoxels];
  for (int s = 0; s < kBlockVoxels; ++s) in[s] = w.v[s] < 0;
  for (int z = 0; z < kBlockDim; ++z)
    for (int y = 0; y < kBlockDim; ++y) {
      uint64_t bytes;
      std::memcpy(&bytes, in + localIndex(0, y, z), sizeof bytes);
      rows[z][y] = uint32_t((bytes * 0x0102040810204080ull) >> 56);
    }
}

// Max |f_B| (world units) over the zero crossings on the +x, +y, +z lattice edges of the samples of
// one block (the marching-cubes vertices), interpolated linearly along the edge. Sign changes are found
// with 8-bit row masks, so only the crossing edges are visited.
double blockCrossingDistance(const SdfGrid& frame, const TargetField& target, int64_t linear, const Coord& dims,
                             const SdfGrid* region) {
  const Coord b = frame.blockCoord(linear);
  if (tileOnly(frame, b)) return 0;
  if (region && region->slot(b) == SdfGrid::kOutsideTile) return 0;
  // Region views (everything inside without a region): an edge counts when both its ends are inside,
  // since a surface of A lying on the region's boundary is kept by design, however far from B.
  const BlockView all{nullptr, -1.0f, true};
  const BlockView reg = region ? viewOf(*region, b) : all;
  const BlockView own = viewOf(frame, b);
  BlockView next[3], regNext[3];
  for (int a = 0; a < 3; ++a) {
    Coord n = b;
    n[a] += 1;
    next[a] = viewOf(frame, n);
    regNext[a] = region ? viewOf(*region, n) : all;
  }
  const Coord base{b.i * kBlockDim, b.j * kBlockDim, b.k * kBlockDim};
  // The crossing edges first, then f_B at their ends only (about a quarter of the block's samples:
  // computing f_B is most of the cost where the target is analytic). An end is a sample of the block
  // (0..511) or one on the near face of the +x, +y or +z block (512 + 64 a + the face position).
  constexpr int kEnds = kBlockVoxels + 3 * kBlockDim * kBlockDim;
  struct Edge {
    int16_t from, to;
    double theta;
  };
  Edge edges[3 * kBlockVoxels];
  int count = 0;
  uint8_t needed[kEnds] = {};
  auto cross = [&](int from, int to, float v, float w) {
    edges[count++] = Edge{int16_t(from), int16_t(to), double(v) / (double(v) - double(w))};
    needed[from] = needed[to] = 1;
  };
  // Whether the sample one step along axis a from local coordinate c lies in the domain.
  auto inside = [&](int a, int c) { return base[a] + c + 1 < dims[a]; };
  uint32_t rows[kBlockDim][kBlockDim];  // [z][y]
  blockRowMasks(own, rows);
  for (int z = 0; z < kBlockDim; ++z)
    for (int y = 0; y < kBlockDim; ++y) {
      const uint32_t m = rows[z][y];
      // x edges: within the row, then into the +x block (its first sample only).
      uint32_t xs = (m ^ (m >> 1)) & 0x7Fu;
      if (next[0].inDomain && inside(0, kBlockDim - 1) && ((m >> 7) != uint32_t(next[0].at(localIndex(0, y, z)) < 0)))
        xs |= 0x80u;
      // y edges: to the next row, or to the +y block's first row.
      const uint32_t my = y + 1 < kBlockDim ? rows[z][y + 1] : (next[1].inDomain ? rowMask(next[1], 0, z) : m);
      const uint32_t ys = y + 1 < kBlockDim || inside(1, y) ? m ^ my : 0u;
      const uint32_t mz = z + 1 < kBlockDim ? rows[z + 1][y] : (next[2].inDomain ? rowMask(next[2], y, 0) : m);
      const uint32_t zs = z + 1 < kBlockDim || inside(2, z) ? m ^ mz : 0u;
      uint32_t rx = 0xFFu, ry = 0xFFu, rz = 0xFFu;  // without a region every edge counts
      if (region) {
        const uint32_t r = rowMask(reg, y, z);
        rx = r & ((r >> 1) | (rowMask(regNext[0], y, z) << 7));
        ry = r & (y + 1 < kBlockDim ? rowMask(reg, y + 1, z) : rowMask(regNext[1], 0, z));
        rz = r & (z + 1 < kBlockDim ? rowMask(reg, y, z + 1) : rowMask(regNext[2], y, 0));
      }
      xs &= rx;
      for (uint32_t bits = xs; bits; bits &= bits - 1) {
        const int x = __builtin_ctz(bits), l = localIndex(x, y, z);
        if (x + 1 < kBlockDim)
          cross(l, l + 1, own.at(l), own.at(l + 1));
        else
          cross(l, kBlockVoxels + z * kBlockDim + y, own.at(l), next[0].at(localIndex(0, y, z)));
      }
      for (uint32_t bits = ys & ry; bits; bits &= bits - 1) {
        const int x = __builtin_ctz(bits), l = localIndex(x, y, z);
        if (y + 1 < kBlockDim)
          cross(l, l + kBlockDim, own.at(l), own.at(l + kBlockDim));
        else
          cross(l, kBlockVoxels + 64 + z * kBlockDim + x, own.at(l), next[1].at(localIndex(x, 0, z)));
      }
      for (uint32_t bits = zs & rz; bits; bits &= bits - 1) {
        const int x = __builtin_ctz(bits), l = localIndex(x, y, z);
        if (z + 1 < kBlockDim)
          cross(l, l + kBlockDim * kBlockDim, own.at(l), own.at(l + kBlockDim * kBlockDim));
        else
          cross(l, kBlockVoxels + 128 + y * kBlockDim + x, own.at(l), next[2].at(localIndex(x, y, 0)));
      }
    }
  if (count == 0) return 0;
  // f_B at the needed ends, as one batch.
  Coord at[kEnds];
  int16_t slotOf[kEnds];
  int wanted = 0;
  for (int e = 0; e < kEnds; ++e) {
    if (!needed[e]) continue;
    slotOf[e] = int16_t(wanted);
    if (e < kBlockVoxels) {
      at[wanted++] = Coord{base.i + (e & 7), base.j + ((e >> 3) & 7), base.k + (e >> 6)};
    } else {
      const int a = (e - kBlockVoxels) / 64, f = (e - kBlockVoxels) % 64;
      const int u = f % kBlockDim, w = f / kBlockDim;  // face position: (y, z), (x, z) or (x, y)
      Coord c = a == 0 ? Coord{base.i + kBlockDim, base.j + u, base.k + w}
                       : (a == 1 ? Coord{base.i + u, base.j + kBlockDim, base.k + w}
                                 : Coord{base.i + u, base.j + w, base.k + kBlockDim});
      at[wanted++] = c;
    }
  }
  float fb[kEnds];
  target.samples(at, size_t(wanted), fb);
  double far = 0;
  for (int e = 0; e < count; ++e) {
    const double theta = edges[e].theta;
    far = std::max(far, std::fabs((1 - theta) * fb[slotOf[edges[e].from]] + theta * fb[slotOf[edges[e].to]]));
  }
  return far;
}

}  // namespace

// Blocks whose samples or +x/+y/+z edges can hold a zero crossing of g.
std::vector<int64_t> crossingBlocks(const SdfGrid& g) {
  std::vector<int64_t> out;
  for (int64_t l = 0; l < int64_t(g.blockCount()); ++l)
    if (!tileOnly(g, g.blockCoord(l))) out.push_back(l);
  return out;
}

double crossingDistance(const SdfGrid& frame, TargetField& target, const std::vector<int64_t>& blocks,
                        const SdfGrid* region) {
  const Coord nb = frame.blockDims();
  if (!target.analytic()) {  // mesh targets read cached blocks
    // The crossings on a block's +x/+y/+z edges reach one sample into the next block.
    std::vector<int64_t> need = blocks;
    for (int64_t l : blocks) {
      const Coord c = frame.blockCoord(l);
      for (int a = 0; a < 3; ++a) {
        Coord n = c;
        n[a] += 1;
        if (n[a] < nb[a]) need.push_back(frame.blockLinear(n));
      }
    }
    std::sort(need.begin(), need.end());
    need.erase(std::unique(need.begin(), need.end()), need.end());
    target.prepare(need);
  }
  const double h = frame.voxelSize();
  const Coord dims = frame.voxelDims();
  // A crossing's |f_B| is interpolated from a sample of the block and one of a +x/+y/+z neighbour, so
  // max |f_B| over those four blocks bounds it: visit blocks by decreasing bound, in batches, and stop
  // where the bound cannot beat the maximum found. The maximum is exact and order-independent.
  std::vector<float> bound(blocks.size());
  for (size_t n = 0; n < blocks.size(); ++n) {
    const Coord c = frame.blockCoord(blocks[n]);
    float m = target.blockBound(blocks[n]);
    for (int a = 0; a < 3; ++a) {
      Coord q = c;
      q[a] += 1;
      if (q[a] < nb[a]) m = std::max(m, target.blockBound(frame.blockLinear(q)));
    }
    bound[n] = m;
  }
  std::vector<int32_t> order(blocks.size());
  for (size_t n = 0; n < order.size(); ++n) order[n] = int32_t(n);
  std::sort(order.begin(), order.end(), [&](int32_t x, int32_t y) { return bound[size_t(x)] > bound[size_t(y)]; });
  // One parallel region (short regions stall at their barrier when a thread is descheduled); threads
  // share the best maximum so far and skip blocks whose bound cannot beat it.
  std::atomic<double> best{0.0};
#pragma omp parallel for schedule(dynamic, 16)
  for (int64_t o = 0; o < int64_t(order.size()); ++o) {
    const size_t n = size_t(order[size_t(o)]);
    double cur = best.load(std::memory_order_relaxed);
    if (double(bound[n]) / h <= cur) continue;
    const double d = blockCrossingDistance(frame, target, blocks[n], dims, region) / h;
    while (d > cur && !best.compare_exchange_weak(cur, d, std::memory_order_relaxed)) {
    }
  }
  const double far = best.load();
  return far;
}

namespace {
// Per block: the samples where the frame and B differ (inside the region, if any), their summed |f_B|,
// and those of them farther than `far` (world units) from S_B with their largest |f_B|.
struct BlockDiff {
  int64_t differ = 0, farther = 0;
  double weighted = 0, depth = 0;
};

std::vector<BlockDiff> diffBlocks(const SdfGrid& frame, TargetField& target, const SdfGrid* region,
                                  const std::vector<int64_t>& blocks, double far) {
  target.prepare(blocks);
  // Per-block partial results, summed in block order by the callers: the report is then identical for any
  // thread count.
  std::vector<BlockDiff> out(blocks.size());
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < int64_t(blocks.size()); ++n) {
    const int32_t slot = frame.slotLinear(blocks[size_t(n)]);
    float scratch[kBlockVoxels];
    const float* fb = target.block(blocks[size_t(n)], scratch);
    const float* v = slot >= 0 ? frame.leaf(slot).v : nullptr;
    const bool tileInside = slot == SdfGrid::kInsideTile;
    const BlockView inRegion =
        region ? viewOf(*region, frame.blockCoord(blocks[size_t(n)])) : BlockView{nullptr, -1.0f, true};
    BlockDiff& b = out[size_t(n)];
    for (int l = 0; l < kBlockVoxels; ++l) {
      const bool in = v ? v[l] < 0 : tileInside;
      const bool d = in != (fb[l] < 0) && inRegion.at(l) < 0;
      const double f = std::fabs(double(fb[l]));
      b.differ += d;
      b.weighted += d ? f : 0.0;
      b.farther += d && f > far;
      b.depth = std::max(b.depth, d ? f : 0.0);
    }
  }
  return out;
}
}  // namespace

Missed missedSamples(const SdfGrid& frame, TargetField& target, double tolerance, const SdfGrid* region) {
  const double h = frame.voxelSize();
  Missed m;
  for (const BlockDiff& b : diffBlocks(frame, target, region, differingBlocks(frame, target.grid()), tolerance * h))
    if (b.farther > 0) {
      m.count += size_t(b.farther);
      m.depth = std::max(m.depth, b.depth / h);
    }
  return m;
}

void measureFrame(const SdfGrid& frame, TargetField& target, FrameRecord& rec, const SdfGrid* region,
                  const std::vector<int64_t>* known) {
  const std::vector<int64_t> blocks = known ? *known : differingBlocks(frame, target.grid());
  int64_t count = 0;
  double sum = 0;
  for (const BlockDiff& b : diffBlocks(frame, target, region, blocks, 0.0)) {
    count += b.differ;
    sum += b.weighted;
  }
  const double h = frame.voxelSize();
  rec.symmetricDifference = double(count) * h * h * h;
  rec.similarity = sum * h * h * h;
  rec.maxDistanceVoxels = crossingDistance(frame, target, crossingBlocks(frame), region);
}

}  // namespace lm::detail
