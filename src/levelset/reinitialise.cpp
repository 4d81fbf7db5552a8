// Re-initialisation of the narrow band to a signed distance (the seed's eq. 5, |grad phi| = 1).
//
// 1. Interface samples (a 6-neighbour has the other sign) get their distance from the interface itself
//    (see interfaceDistance): exact for planes, O(h^2) on smooth surfaces, so the zero level set barely
//    moves.
// 2. The rest of the band solves the upwind (Godunov) discretisation of |grad d| = 1 outward from those
//    samples. It is solved by Jacobi sweeps over all band blocks in parallel: values only decrease, and
//    after about sqrt(3) * bandwidth sweeps they reach the same fixed point that fast marching computes,
//    independently of thread count.
#include "levelmorph/reinitialise.h"

#include <algorithm>
#include <cmath>
#include <array>
#include <limits>

#include "levelmorph/block_halo.h"

namespace lm {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Distance (voxels) from an interface sample to the interface. Two estimates, the smaller wins:
//  - phi / |grad phi| with central differences: exact for planes, O(h^2) on smooth surfaces, and
//    independent of how steep phi is;
//  - the distance to the plane through the axis-wise crossings (linear interpolation), which never
//    underestimates and takes over where the gradient is unreliable (kinks, thin features).
// Derivative along one axis from the two neighbours; a neighbour clamped at the band edge carries no
// slope information, so the one-sided difference with the other is used instead.
double slope(double lo, double mid, double hi, double bg) {
  const bool loOk = std::fabs(lo) < bg, hiOk = std::fabs(hi) < bg;
  if (loOk && hiOk) return 0.5 * (hi - lo);
  if (hiOk) return hi - mid;
  if (loOk) return mid - lo;
  return 0;
}

float interfaceDistance(const float* p, int c, float bg) {
  const double v = p[c];
  const bool in = v < 0;
  const int stride[3] = {1, kPadded<1>, kPadded<1> * kPadded<1>};
  double inv2 = 0, grad2 = 0;
  for (int a = 0; a < 3; ++a) {
    double delta = 2;  // > 1: no crossing along this axis
    for (int s : {-stride[a], stride[a]}) {
      const double n = p[c + s];
      if ((n < 0) != in) delta = std::min(delta, v / (v - n));
    }
    if (delta <= 1) {
      if (delta <= 0) return 0;
      inv2 += 1 / (delta * delta);
    }
    const double g = slope(p[c - stride[a]], v, p[c + stride[a]], bg);
    grad2 += g * g;
  }
  double d = 1 / std::sqrt(inv2);
  if (grad2 > 0) d = std::min(d, std::fabs(v) / std::sqrt(grad2));
  return float(d);
}

// First-order Godunov solution of |grad d| = 1 (unit spacing) from the smallest neighbour per axis.
float godunov(float a, float b, float c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
  if (a == kInf) return kInf;
  float d = a + 1;
  if (d <= b) return d;
  d = 0.5f * (a + b + std::sqrt(2 - (a - b) * (a - b)));
  if (d <= c) return d;
  const float s = a + b + c;
  return (s + std::sqrt(s * s - 3 * (a * a + b * b + c * c - 1))) / 3;
}

// Marks the blocks to keep: those with interface samples and their 26 neighbours.
std::vector<int64_t> bandBlocks(const SdfGrid& g) {
  std::vector<char> hasInterface(g.leafCount(), 0);
#pragma omp parallel for schedule(static)
  for (int64_t s = 0; s < int64_t(g.leafCount()); ++s) {
    float p[kPadded<1> * kPadded<1> * kPadded<1>];
    gatherHalo<1>(g, int32_t(s), p);
    for (int z = 0; z < kBlockDim && !hasInterface[size_t(s)]; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x) {
          const int c = padIndex<1>(x, y, z);
          const bool in = p[c] < 0;
          if ((p[c - 1] < 0) != in || (p[c + 1] < 0) != in || (p[c - kPadded<1>] < 0) != in ||
              (p[c + kPadded<1>] < 0) != in || (p[c - kPadded<1> * kPadded<1>] < 0) != in ||
              (p[c + kPadded<1> * kPadded<1>] < 0) != in) {
            hasInterface[size_t(s)] = 1;
            break;
          }
        }
  }
  std::vector<char> keep(g.blockCount(), 0);
  const Coord nb = g.blockDims();
  for (size_t s = 0; s < g.leafCount(); ++s) {
    if (!hasInterface[s]) continue;
    const Coord b = g.leafBlock(int32_t(s));
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Coord n{b.i + dx, b.j + dy, b.k + dz};
          if (n.i >= 0 && n.j >= 0 && n.k >= 0 && n.i < nb.i && n.j < nb.j && n.k < nb.k) keep[size_t(g.blockLinear(n))] = 1;
        }
  }
  std::vector<int64_t> out;
  for (size_t l = 0; l < keep.size(); ++l)
    if (keep[l]) out.push_back(int64_t(l));
  return out;
}

}  // namespace

void reinitialise(SdfGrid& g) {
  g.setLeaves(bandBlocks(g));
  const int64_t nl = int64_t(g.leafCount());
  const float band = g.bandwidth();
  // Unsigned distance (voxels) per band sample; fixed[] marks interface samples.
  std::vector<Block> dist(static_cast<size_t>(nl)), next;
  std::vector<std::array<uint8_t, kBlockVoxels>> fixed(static_cast<size_t>(nl));
#pragma omp parallel for schedule(static)
  for (int64_t s = 0; s < nl; ++s) {
    float p[kPadded<1> * kPadded<1> * kPadded<1>];
    gatherHalo<1>(g, int32_t(s), p);
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x) {
          const int c = padIndex<1>(x, y, z), l = localIndex(x, y, z);
          const bool in = p[c] < 0;
          const bool iface = (p[c - 1] < 0) != in || (p[c + 1] < 0) != in || (p[c - kPadded<1>] < 0) != in ||
                             (p[c + kPadded<1>] < 0) != in || (p[c - kPadded<1> * kPadded<1>] < 0) != in ||
                             (p[c + kPadded<1> * kPadded<1>] < 0) != in;
          fixed[size_t(s)][size_t(l)] = iface;
          dist[size_t(s)].v[l] = iface ? interfaceDistance(p, c, g.background()) : kInf;
        }
  }
  // Jacobi sweeps until nothing changes (bounded by the band's causal depth).
  next = dist;
  const int maxSweeps = int(std::ceil(2 * band)) + 4;
  for (int sweep = 0; sweep < maxSweeps; ++sweep) {
    int changed = 0;
#pragma omp parallel for schedule(static) reduction(| : changed)
    for (int64_t s = 0; s < nl; ++s) {
      float p[kPadded<1> * kPadded<1> * kPadded<1>];
      gatherHalo<1>(g, g.leafBlock(int32_t(s)), [&](int32_t t) { return dist[size_t(t)].v; }, kInf, kInf, p);
      for (int z = 0; z < kBlockDim; ++z)
        for (int y = 0; y < kBlockDim; ++y)
          for (int x = 0; x < kBlockDim; ++x) {
            const int c = padIndex<1>(x, y, z), l = localIndex(x, y, z);
            if (fixed[size_t(s)][size_t(l)]) continue;
            const float d = godunov(std::min(p[c - 1], p[c + 1]), std::min(p[c - kPadded<1>], p[c + kPadded<1>]),
                                    std::min(p[c - kPadded<1> * kPadded<1>], p[c + kPadded<1> * kPadded<1>]));
            // Beyond the band the value is only clamped, so stop propagating there.
            const float nd = d > band ? (p[c] == kInf ? band + 1 : p[c]) : std::min(d, p[c]);
            if (nd != p[c]) changed = 1;
            next[size_t(s)].v[l] = nd;
          }
    }
    std::swap(dist, next);
    if (!changed) break;
  }
  const float h = float(g.voxelSize()), bg = g.background();
#pragma omp parallel for schedule(static)
  for (int64_t s = 0; s < nl; ++s) {
    float* v = g.leaf(int32_t(s)).v;
    for (int l = 0; l < kBlockVoxels; ++l) {
      const float d = std::min(dist[size_t(s)].v[l] * h, bg);
      v[l] = v[l] < 0 ? -d : d;
    }
  }
  g.compact();
}

}  // namespace lm
