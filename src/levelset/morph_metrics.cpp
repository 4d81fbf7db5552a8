#include "morph_metrics.h"

#include <algorithm>
#include <cmath>

namespace lm::detail {

std::vector<int64_t> differingBlocks(const SdfGrid& f, const SdfGrid& b) {
  std::vector<int64_t> out;
  for (int64_t l = 0; l < int64_t(f.blockCount()); ++l) {
    const int32_t sf = f.slotLinear(l), sb = b.slotLinear(l);
    if (sf >= 0 || sb >= 0 || sf != sb) out.push_back(l);
  }
  return out;
}

void measureFrame(const SdfGrid& frame, TargetField& target, FrameRecord& rec) {
  const std::vector<int64_t> blocks = differingBlocks(frame, target.grid());
  // The crossings of the frame may reach one sample into a neighbouring block.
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
  // Per-block partial results, summed in block order afterwards: the report is then identical for any
  // thread count.
  std::vector<int64_t> differ(blocks.size(), 0);
  std::vector<double> weighted(blocks.size(), 0.0), worst(blocks.size(), 0.0);
  const Coord axis[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < int64_t(blocks.size()); ++n) {
    const Coord b = frame.blockCoord(blocks[size_t(n)]);
    for (int l = 0; l < kBlockVoxels; ++l) {
      const Coord c{b.i * kBlockDim + (l & 7), b.j * kBlockDim + ((l >> 3) & 7), b.k * kBlockDim + (l >> 6)};
      const float v = frame.value(c), fb = target.at(c);
      if ((v < 0) != (fb < 0)) {
        ++differ[size_t(n)];
        weighted[size_t(n)] += std::fabs(double(fb));
      }
      for (const Coord& ax : axis) {
        const Coord d = c + ax;
        if (!frame.inDomain(d)) continue;
        const float w = frame.value(d);
        if ((v < 0) == (w < 0)) continue;
        const double theta = double(v) / (double(v) - double(w));
        const double fx = (1 - theta) * fb + theta * target.at(d);
        worst[size_t(n)] = std::max(worst[size_t(n)], std::fabs(fx) / h);
      }
    }
  }
  int64_t count = 0;
  double sum = 0, far = 0;
  for (size_t n = 0; n < blocks.size(); ++n) {
    count += differ[n];
    sum += weighted[n];
    far = std::max(far, worst[n]);
  }
  rec.symmetricDifference = double(count) * h * h * h;
  rec.similarity = sum * h * h * h;
  rec.maxDistanceVoxels = far;
}

}  // namespace lm::detail
