// Test-local helpers: SdfGrids filled directly from analytic distance functions (independent of the
// rasteriser), and a few exact signed distance functions.
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

#include "levelmorph/sdf_grid.h"
#include "levelmorph/vec.h"

namespace lm::test {

// A narrow-band grid of `dist` over `box` with voxel size h. `dist` must be 1-Lipschitz (a true signed
// distance, or a bound like the min/max of distances) so that a block whose centre is farther than
// background + half a block diagonal from the surface holds only clamped values and can be a tile.
template <class Dist>
SdfGrid analyticGrid(const BBox& box, double h, Dist dist, float bandwidth = kDefaultBandwidth) {
  SdfGrid g = SdfGrid::covering(box, h, bandwidth);
  const float bg = g.background();
  const double reach = bg + 0.5 * (kBlockDim - 1) * std::sqrt(3.0) * h;
  std::vector<int64_t> near;
  for (int64_t n = 0; n < int64_t(g.blockCount()); ++n) {
    Coord b = g.blockCoord(n);
    const double c = 0.5 * (kBlockDim - 1);
    Vec3 centre = g.worldOf(Vec3{b.i * kBlockDim + c, b.j * kBlockDim + c, b.k * kBlockDim + c});
    double d = dist(centre);
    if (std::fabs(d) <= reach) {
      near.push_back(n);
    } else if (d < 0) {
      g.setTile(b, true);
    }
  }
  g.setLeaves(near);
  const int32_t leaves = int32_t(g.leafCount());
#pragma omp parallel for schedule(dynamic, 16)
  for (int32_t s = 0; s < leaves; ++s) {
    Coord b = g.leafBlock(s);
    float* v = g.leaf(s).v;
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x) {
          Vec3 p = g.worldOf(Coord{b.i * kBlockDim + x, b.j * kBlockDim + y, b.k * kBlockDim + z});
          v[localIndex(x, y, z)] = float(std::clamp(dist(p), -double(bg), double(bg)));
        }
  }
  return g;
}

inline double sphereDist(const Vec3& p, const Vec3& c, double r) { return length(p - c) - r; }

// Exact distance to the axis-aligned box of half-sizes `half` centred at the origin.
inline double boxDist(const Vec3& p, const Vec3& half) {
  Vec3 q = vabs(p) - half;
  Vec3 qp = vmax(q, Vec3{0, 0, 0});
  return length(qp) + std::min(std::max({q.x, q.y, q.z}), 0.0);
}

// Torus around the z axis: major radius R, minor radius r.
inline double torusDist(const Vec3& p, double R, double r) {
  double qx = std::sqrt(p.x * p.x + p.y * p.y) - R;
  return std::sqrt(qx * qx + p.z * p.z) - r;
}

// Rotation about an axis (unit vector) by angle `a`, Rodrigues' formula.
inline Vec3 rotate(const Vec3& v, const Vec3& axis, double a) {
  return v * std::cos(a) + cross(axis, v) * std::sin(a) + axis * (dot(axis, v) * (1 - std::cos(a)));
}

}  // namespace lm::test
