#include "morph_metrics.h"

#include <algorithm>
#include <atomic>
#include <cmath>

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
// Max |f_B| (world units) over the zero crossings on the +x, +y, +z lattice edges of the samples of
// one block (the marching-cubes vertices), interpolated linearly along the edge.
double blockCrossingDistance(const SdfGrid& frame, const TargetField& target, int64_t linear, const Coord& dims) {
  const Coord b = frame.blockCoord(linear);
  if (tileOnly(frame, b)) return 0;
  const float* fb = target.block(linear);
  float p[kPadded<1> * kPadded<1> * kPadded<1>];
  gatherHalo<1>(frame, b, [&](int32_t t) { return frame.leaf(t).v; }, frame.background(), -frame.background(), p);
  const int step[3] = {1, kPadded<1>, kPadded<1> * kPadded<1>};
  double far = 0;
  for (int z = 0; z < kBlockDim; ++z)
    for (int y = 0; y < kBlockDim; ++y)
      for (int x = 0; x < kBlockDim; ++x) {
        const int c = padIndex<1>(x, y, z);
        const float v = p[c];
        for (int a = 0; a < 3; ++a) {
          const float w = p[c + step[a]];
          if ((v < 0) == (w < 0)) continue;
          Coord d{b.i * kBlockDim + x, b.j * kBlockDim + y, b.k * kBlockDim + z};
          d[a] += 1;
          if (d[a] >= dims[a]) continue;
          const double theta = double(v) / (double(v) - double(w));
          far = std::max(far, std::fabs((1 - theta) * fb[localIndex(x, y, z)] + theta * target.at(d)));
        }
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

double crossingDistance(const SdfGrid& frame, TargetField& target, const std::vector<int64_t>& blocks) {
  // The crossings on a block's +x/+y/+z edges reach one sample into the next block.
  std::vector<int64_t> need = blocks;
  const Coord nb = frame.blockDims();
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
  target.ensure(need);
  const double h = frame.voxelSize();
  const Coord dims = frame.voxelDims();
  // A crossing's |f_B| is interpolated from a sample of the block and one of a +x/+y/+z neighbour, so
  // max |f_B| over those four blocks bounds it: visit blocks by decreasing bound, in batches, and stop
  // where the bound cannot beat the maximum found. The maximum is exact and order-independent.
  std::vector<float> bound(blocks.size());
  for (size_t n = 0; n < blocks.size(); ++n) {
    const Coord c = frame.blockCoord(blocks[n]);
    float m = target.blockMaxAbs(blocks[n]);
    for (int a = 0; a < 3; ++a) {
      Coord q = c;
      q[a] += 1;
      if (q[a] < nb[a]) m = std::max(m, target.blockMaxAbs(frame.blockLinear(q)));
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
    const double d = blockCrossingDistance(frame, target, blocks[n], dims) / h;
    while (d > cur && !best.compare_exchange_weak(cur, d, std::memory_order_relaxed)) {
    }
  }
  const double far = best.load();
  return far;
}

void measureFrame(const SdfGrid& frame, TargetField& target, FrameRecord& rec) {
  const std::vector<int64_t> blocks = differingBlocks(frame, target.grid());
  target.ensure(blocks);
  // Per-block partial results, summed in block order afterwards: the report is then identical for any
  // thread count.
  std::vector<int64_t> differ(blocks.size(), 0);
  std::vector<double> weighted(blocks.size(), 0.0);
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < int64_t(blocks.size()); ++n) {
    const int32_t slot = frame.slotLinear(blocks[size_t(n)]);
    const float* fb = target.block(blocks[size_t(n)]);
    const float* v = slot >= 0 ? frame.leaf(slot).v : nullptr;
    const bool tileInside = slot == SdfGrid::kInsideTile;
    int64_t diff = 0;
    double wsum = 0;
    for (int l = 0; l < kBlockVoxels; ++l) {
      const bool in = v ? v[l] < 0 : tileInside;
      const bool d = in != (fb[l] < 0);
      diff += d;
      wsum += d ? std::fabs(double(fb[l])) : 0.0;
    }
    differ[size_t(n)] = diff;
    weighted[size_t(n)] = wsum;
  }
  int64_t count = 0;
  double sum = 0;
  for (size_t n = 0; n < blocks.size(); ++n) {
    count += differ[n];
    sum += weighted[n];
  }
  const double h = frame.voxelSize();
  rec.symmetricDifference = double(count) * h * h * h;
  rec.similarity = sum * h * h * h;
  rec.maxDistanceVoxels = crossingDistance(frame, target, crossingBlocks(frame));
}

}  // namespace lm::detail
