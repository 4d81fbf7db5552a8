// Shared by morph_pde_test.cpp and morph_pde_slowtest.cpp: cases on the morph lattice and measures of
// the zero level set.
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "../../src/levelset/morph_pde.h"
#include "levelmorph/rasterise.h"

namespace lm::pdetest {

inline const BBox kUnit{{-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}};

// A and B rasterised on the lattice of `box` with n voxels across it.
struct Case {
  SdfGrid lattice, phi;
  std::unique_ptr<TargetField> target;
  Case(const Solid& a, const Solid& b, int n, const BBox& box = kUnit) {
    LatticeOptions lo;
    lo.resolution = n;
    lattice = makeLattice(box, lo);
    phi = lattice;
    rasteriseSolid(a, phi);
    target = std::make_unique<TargetField>(b, lattice);
  }
};

// Zero crossings of phi on the lattice edges (world positions, linear interpolation). Tiles hold
// +-background, so every crossing starts at a sample of a leaf.
inline std::vector<Vec3> crossings(const SdfGrid& g) {
  std::vector<Vec3> out;
  const Coord d = g.voxelDims();
  for (size_t s = 0; s < g.leafCount(); ++s) {
    const Coord b = g.leafBlock(int32_t(s));
    for (int n = 0; n < kBlockVoxels; ++n) {
      const Coord c{b.i * kBlockDim + (n & 7), b.j * kBlockDim + ((n >> 3) & 7), b.k * kBlockDim + (n >> 6)};
      const float a = g.leaf(int32_t(s)).v[n];
      for (int ax = 0; ax < 3; ++ax) {
        Coord m = c;
        m[ax] += 1;
        if (m[ax] >= d[ax]) continue;
        const float v = g.value(m);
        if ((a < 0) == (v < 0)) continue;
        Vec3 p = g.worldOf(c);
        p[ax] += double(a) / (double(a) - double(v)) * g.voxelSize();
        out.push_back(p);
      }
    }
  }
  return out;
}

struct RadiusStats {
  double mean = 0, minR = 1e9, maxR = 0;
};
inline RadiusStats radius(const SdfGrid& g) {
  RadiusStats s;
  const auto pts = crossings(g);
  for (const Vec3& p : pts) {
    const double r = length(p);
    s.mean += r;
    s.minR = std::min(s.minR, r);
    s.maxR = std::max(s.maxR, r);
  }
  s.mean /= double(pts.size());
  return s;
}

// Runs a concentric-sphere morph (F = -f_B = R - r: dr/dt = R - r, r(t) = R - (R - r0) e^{-t}) and
// returns the worst |mean crossing radius - r(t)| in voxels over the checkpoints, printing each.
// The crossings of an exact sphere's distance are exact to ~h^2 / (8 r) (0.004 voxel here).
inline double sphereError(double r0, double R, int n, const PdeOptions& opt, const char* label,
                          double* worstSpread = nullptr) {
  Case c(Solid::sphere(r0), Solid::sphere(R), n);
  detail::PdeMorpher m(c.phi, *c.target, opt);
  const double h = c.lattice.voxelSize();
  double worst = 0, spread = 0;
  for (double t : {0.25, 0.5, 1.0, 2.0}) {
    EXPECT_DOUBLE_EQ(m.advance(t, 0.0, 100000), t);
    const RadiusStats s = radius(m.phi());
    const double expect = R - (R - r0) * std::exp(-t);
    const double err = (s.mean - expect) / h;
    std::printf("[%s] t=%.2f steps=%d r=%.5f expect=%.5f err=%+.3f vox  spread=%.3f vox\n", label, t, m.steps(), s.mean,
                expect, err, (s.maxR - s.minR) / h);
    worst = std::max(worst, std::fabs(err));
    spread = std::max(spread, (s.maxR - s.minR) / h);
  }
  if (worstSpread) *worstSpread = spread;
  return worst;
}

}  // namespace lm::pdetest
