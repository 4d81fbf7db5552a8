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
#include <array>
#include <cmath>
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

bool isInterface(const float* p, int c) {
  const bool in = p[c] < 0;
  constexpr int sy = kPadded<1>, sz = kPadded<1> * kPadded<1>;
  return (p[c - 1] < 0) != in || (p[c + 1] < 0) != in || (p[c - sy] < 0) != in || (p[c + sy] < 0) != in ||
         (p[c - sz] < 0) != in || (p[c + sz] < 0) != in;
}

// Blocks the new band needs: those with interface samples, and the neighbours that samples within
// (bandwidth + 1) voxels of an interface sample reach into.
std::vector<int64_t> bandBlocks(const SdfGrid& g) {
  const int reach = int(std::floor(g.bandwidth())) + 1;
  std::vector<uint32_t> need(g.leafCount(), 0);  // bit (dz+1)*9 + (dy+1)*3 + (dx+1): neighbour needed
#pragma omp parallel for schedule(static)
  for (int64_t s = 0; s < int64_t(g.leafCount()); ++s) {
    float p[kPadded<1> * kPadded<1> * kPadded<1>];
    gatherHalo<1>(g, int32_t(s), p);
    bool lo[3] = {}, hi[3] = {}, any = false;
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x) {
          if (!isInterface(p, padIndex<1>(x, y, z))) continue;
          any = true;
          const int c[3] = {x, y, z};
          for (int a = 0; a < 3; ++a) {
            lo[a] |= c[a] < reach;
            hi[a] |= c[a] >= kBlockDim - reach;
          }
        }
    if (!any) continue;
    uint32_t mask = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int d[3] = {dx, dy, dz};
          bool ok = true;
          for (int a = 0; a < 3; ++a) ok &= d[a] == 0 || (d[a] < 0 ? lo[a] : hi[a]);
          if (ok) mask |= 1u << ((dz + 1) * 9 + (dy + 1) * 3 + (dx + 1));
        }
    need[size_t(s)] = mask;
  }
  std::vector<uint8_t> keep(g.blockCount(), 0);
  const Coord nb = g.blockDims();
  for (size_t s = 0; s < g.leafCount(); ++s) {
    if (!need[s]) continue;
    const Coord b = g.leafBlock(int32_t(s));
    for (int bit = 0; bit < 27; ++bit) {
      if (!(need[s] >> bit & 1)) continue;
      const Coord n{b.i + bit % 3 - 1, b.j + (bit / 3) % 3 - 1, b.k + bit / 9 - 1};
      if (n.i >= 0 && n.j >= 0 && n.k >= 0 && n.i < nb.i && n.j < nb.j && n.k < nb.k)
        keep[size_t(g.blockLinear(n))] = 1;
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
          const bool iface = isInterface(p, c);
          fixed[size_t(s)][size_t(l)] = iface;
          dist[size_t(s)].v[l] = iface ? interfaceDistance(p, c, g.background()) : kInf;
        }
  }
  // Jacobi sweeps until nothing changes (bounded by the band's causal depth). Only blocks that changed,
  // or touch one that did, are swept again.
  next = dist;
  std::vector<uint8_t> active(size_t(nl), 1), changed(size_t(nl), 0);
  std::vector<int32_t> neighbours(size_t(nl) * 6, -1);
  for (int64_t s = 0; s < nl; ++s) {
    const Coord b = g.leafBlock(int32_t(s));
    for (int a = 0; a < 3; ++a)
      for (int d = -1; d <= 1; d += 2) {
        Coord n = b;
        n[a] += d;
        if (n[a] >= 0 && n[a] < g.blockDims()[a]) neighbours[size_t(s) * 6 + size_t(a * 2 + (d > 0))] = g.slot(n);
      }
  }
  const int maxSweeps = int(std::ceil(2 * band)) + 4;
  for (int sweep = 0; sweep < maxSweeps; ++sweep) {
#pragma omp parallel for schedule(dynamic, 8)
    for (int64_t s = 0; s < nl; ++s) {
      changed[size_t(s)] = 0;
      if (!active[size_t(s)]) continue;
      float p[kPadded<1> * kPadded<1> * kPadded<1>];
      gatherHalo<1>(
          g, g.leafBlock(int32_t(s)), [&](int32_t t) { return dist[size_t(t)].v; }, kInf, kInf, p);
      bool any = false;
      for (int z = 0; z < kBlockDim; ++z)
        for (int y = 0; y < kBlockDim; ++y)
          for (int x = 0; x < kBlockDim; ++x) {
            const int c = padIndex<1>(x, y, z), l = localIndex(x, y, z);
            if (fixed[size_t(s)][size_t(l)]) continue;
            const float d = godunov(std::min(p[c - 1], p[c + 1]), std::min(p[c - kPadded<1>], p[c + kPadded<1>]),
                                    std::min(p[c - kPadded<1> * kPadded<1>], p[c + kPadded<1> * kPadded<1>]));
            // Beyond the band the value is only clamped, so stop propagating there.
            const float nd = d > band ? (p[c] == kInf ? band + 1 : p[c]) : std::min(d, p[c]);
            // Converged to float noise: stop re-sweeping this block (values still take the smaller one).
            any |= p[c] - nd > 1e-5f;
            next[size_t(s)].v[l] = nd;
          }
      changed[size_t(s)] = any;
    }
    std::swap(dist, next);
    bool anyChange = false;
    for (int64_t s = 0; s < nl; ++s) {
      bool act = changed[size_t(s)];
      for (int n = 0; n < 6 && !act; ++n) {
        const int32_t t = neighbours[size_t(s) * 6 + size_t(n)];
        act = t >= 0 && changed[size_t(t)];
      }
      active[size_t(s)] = act;
      anyChange |= changed[size_t(s)];
      // A block skipped this sweep must carry its values into the other buffer too.
      if (!changed[size_t(s)]) next[size_t(s)] = dist[size_t(s)];
    }
    if (!anyChange) break;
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
