// The PDE morph engine: narrow-band upwind Hamilton-Jacobi time stepping of
//   phi_t + F |grad phi| = 0,   F = -f_B   (the seed's eq. 4 on the front; f_B is the full distance of B)
//
// Space: HJ-WENO5 one-sided derivatives (Jiang & Peng 2000) or plain one-sided differences, combined by
//        Godunov's monotone Hamiltonian for the sign of F (hj_weno.h).
// Time:  TVD-RK3 (Shu & Osher 1988), TVD-RK2 (Heun) or forward Euler; dt = cfl * h / max|F| over the
//        samples that are updated (the band near the front), shortened to land on t1 exactly.
// Band:  the leaves of phi. A sample is updated when it or one of its 6 neighbours lies inside the band
//        (|phi| < background); the rest of a leaf holds +-background and is frozen. Values are clamped to
//        +-background after every stage. Re-initialisation (reinitialise(), which also rebuilds the
//        leaves around the moved front; f_B is then ensure()d for the new leaves) runs every
//        reinitInterval() steps, counted on the global step count, so the trajectory does not depend on
//        how the caller splits advance() calls (the morph driver calls it one step at a time first).
// Front: frontDistanceVoxels() measures the front itself: |f_B| at the zero crossings of phi on the
//        lattice edges (f_B interpolated like the crossing). A sample next to the interface may lie up to
//        a voxel from it, so max |f_B| over such samples would stay near 1 voxel even on S_B.
//        With a region, F = 0 outside it, and the measure takes F's masked f_B there: the front counts
//        only where it may move, so a restricted morph can converge.
//
// Data layout and speed: each stage gathers every leaf once with a 3-sample halo into a dense 14^3 array
// (block_halo.h) and evaluates a block row (8 contiguous samples) as one vector; rows whose samples and
// neighbours are all frozen are skipped. The kernels are compiled for AVX2 and for the baseline and picked
// at run time (same bits). The first stage also yields max |F| and the front distance. Stage buffers are
// per-leaf blocks allocated once per advance() call and after each re-initialisation.
//
// Determinism: every stage writes each leaf from one thread only, reading the previous stage's buffer
// (double buffering; a final stage writes phi in place, which only its own block reads pointwise), and
// the reductions are maxima, which do not depend on the order. phi is byte-identical for any thread count.
#include "morph_pde.h"

#pragma GCC diagnostic ignored "-Wpsabi"  // see Row below

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "hj_weno.h"
#include "levelmorph/block_halo.h"
#include "levelmorph/error.h"
#include "levelmorph/reinitialise.h"

namespace lm::detail {

namespace {

constexpr int kH = 3;  // WENO5 reaches 3 samples each way
constexpr int kP = kPadded<kH>;
constexpr int kP3 = kP * kP * kP;
constexpr int kP1 = kPadded<1>;
constexpr int kP13 = kP1 * kP1 * kP1;
// Re-initialisation interval: the front moves at most cfl voxels per step (its speed is among those the
// step size is taken over), so re-initialising every floor((band - 1) / cfl) steps keeps its drift
// within band - 1 voxels of where the last re-initialisation centred the band (2 voxels for the default
// band of 3): the samples of the front's stencils then still lie in the band or one voxel beyond it.
// opt.reinitEvery may ask for more often. Measured on the sphere tests: drifting 2 voxels between
// re-initialisations is as accurate as 1 (0.01 voxel), at half the re-initialisations.
int reinitInterval(const PdeOptions& opt, float band) {
  const int byDrift = int(std::floor((double(band) - 1) / opt.cfl + 1e-9));
  return std::max(1, std::min(opt.reinitEvery, byDrift));
}

std::vector<int64_t> leafIds(const SdfGrid& g) {
  std::vector<int64_t> ids(g.leafCount());
  for (size_t s = 0; s < ids.size(); ++s) ids[s] = g.leafLinear(int32_t(s));
  return ids;
}

bool interfaceSample(const float* p, int c) {
  constexpr int sy = kP1, sz = kP1 * kP1;
  const bool in = p[c] < 0;
  return (p[c - 1] < 0) != in || (p[c + 1] < 0) != in || (p[c - sy] < 0) != in || (p[c + sy] < 0) != in ||
         (p[c - sz] < 0) != in || (p[c + sz] < 0) != in;
}

// The leaves a front needs: the current leaves plus every block with interface samples and its 26
// neighbours (the band reinitialise() builds), so the front can drift between re-initialisations without
// leaving the leaves.
// Values are kept; new leaves hold their tile's clamped value.
std::vector<int64_t> bandLeaves(const SdfGrid& g) {
  const int64_t nl = int64_t(g.leafCount());
  std::vector<char> hasInterface(size_t(nl), 0);
#pragma omp parallel for schedule(static)
  for (int64_t s = 0; s < nl; ++s) {
    float p[kP13];
    gatherHalo<1>(g, int32_t(s), p);
    for (int z = 0; z < kBlockDim && !hasInterface[size_t(s)]; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x)
          if (interfaceSample(p, padIndex<1>(x, y, z))) hasInterface[size_t(s)] = 1;
  }
  std::vector<char> keep(g.blockCount(), 0);
  const Coord nb = g.blockDims();
  for (int64_t s = 0; s < nl; ++s) {
    keep[size_t(g.leafLinear(int32_t(s)))] = 1;
    if (!hasInterface[size_t(s)]) continue;
    const Coord b = g.leafBlock(int32_t(s));
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Coord n{b.i + dx, b.j + dy, b.k + dz};
          if (n.i >= 0 && n.j >= 0 && n.k >= 0 && n.i < nb.i && n.j < nb.j && n.k < nb.k)
            keep[size_t(g.blockLinear(n))] = 1;
        }
  }
  std::vector<int64_t> out;
  for (size_t l = 0; l < keep.size(); ++l)
    if (keep[l]) out.push_back(int64_t(l));
  return out;
}

// f_B on the leaves of phi, with F = -f_B set to 0 where the region says so (region >= 0).
struct SpeedField {
  std::vector<const float*> fb;  // per leaf slot of phi: 512 values
  std::vector<Block> masked;     // copies for blocks the region cuts
  Block zero{};                  // for blocks wholly outside the region
};

void buildSpeed(const SdfGrid& phi, TargetField& target, const SdfGrid* region, SpeedField& sp) {
  const std::vector<int64_t> ids = leafIds(phi);
  target.ensure(ids);
  const size_t nl = ids.size();
  sp.fb.assign(nl, nullptr);
  sp.masked.clear();
  std::vector<int64_t> cut;  // leaf slots whose block the region's leaves cover
  for (size_t s = 0; s < nl; ++s) {
    const float* fb = target.block(ids[s]);
    if (!fb) throw Error("morph", "internal: target distance missing for a band block");
    sp.fb[s] = fb;
    if (!region) continue;
    const int32_t rs = region->slotLinear(ids[s]);
    if (rs == SdfGrid::kOutsideTile) sp.fb[s] = sp.zero.v;
    if (rs >= 0) cut.push_back(int64_t(s));
  }
  if (cut.empty()) return;
  sp.masked.resize(cut.size());
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < int64_t(cut.size()); ++n) {
    const size_t s = size_t(cut[size_t(n)]);
    const float* r = region->leaf(region->slotLinear(ids[s])).v;
    const float* fb = sp.fb[s];
    float* m = sp.masked[size_t(n)].v;
    for (int l = 0; l < kBlockVoxels; ++l) m[l] = r[l] < 0 ? fb[l] : 0.0f;
  }
  for (size_t n = 0; n < cut.size(); ++n) sp.fb[size_t(cut[n])] = sp.masked[n].v;
}

// A block row: 8 floats as one GCC/Clang vector (two SSE registers, or one AVX register). The helpers
// are internal and always inlined, so passing it by value never meets the (AVX-dependent) call ABI
// (-Wpsabi is silenced at the top of the file for that reason).
typedef float Row __attribute__((vector_size(kBlockDim * sizeof(float))));
static_assert(sizeof(Row) == kBlockDim * sizeof(float));
[[gnu::always_inline]] inline Row load(const float* p) {
  Row v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
[[gnu::always_inline]] inline Row rmin(const Row& a, const Row& b) { return a < b ? a : b; }
[[gnu::always_inline]] inline Row rmax(const Row& a, const Row& b) { return a > b ? a : b; }
[[gnu::always_inline]] inline Row rabs(const Row& a) { return a < 0.0f ? -a : a; }

// Godunov's upwind derivative along the axis with stride s for the row at padded sample r (voxel
// units), with sg = +1 where F > 0 and -1 where F < 0 (hj_weno.h).
template <bool Weno>
[[gnu::always_inline]] inline Row upwind(const float* r, int s, float invh, const Row& sg) {
  Row dm, dp;
  if constexpr (Weno) {
    const Row m3 = load(r - 3 * s), m2 = load(r - 2 * s), m1 = load(r - s), c = load(r), p1 = load(r + s),
              p2 = load(r + 2 * s), p3 = load(r + 3 * s);
    const Row d0 = (m2 - m3) * invh, d1 = (m1 - m2) * invh, d2 = (c - m1) * invh, d3 = (p1 - c) * invh,
              d4 = (p2 - p1) * invh, d5 = (p3 - p2) * invh;
    dm = weno5(d0, d1, d2, d3, d4);
    dp = weno5(d5, d4, d3, d2, d1);
  } else {
    const Row m1 = load(r - s), c = load(r), p1 = load(r + s);
    dm = (c - m1) * invh;
    dp = (p1 - c) * invh;
  }
  return godunovUpwind(dm, dp, sg);
}

[[gnu::always_inline]] inline void store(float* p, const Row& v) { std::memcpy(p, &v, sizeof v); }

// One stage on one block: L = -F |grad phi| = f_B |grad phi| from the block's values p (3-sample halo)
// and its (region-masked) f_B, for the samples that are in the band or next to it ("on"); the others are
// frozen. Raw: out = L (0 where frozen). Otherwise the TVD-RK combination
//   out = clamp(alpha u + beta (w + dt L))  where on,  out = u where frozen,
// with w the block's own values in p and u its values at the start of the step (out may be u: each row
// is read before it is written). Returns max |F| over the samples that are on.
template <bool Weno, bool Raw>
[[gnu::always_inline]] inline float stageBlockBody(const float* p, const float* fb, float bg, float invh,
                                                   const float* u, float alpha, float beta, float dt, float* out) {
  constexpr int sy = kP, sz = kP * kP;
  Row speed{};
  for (int z = 0; z < kBlockDim; ++z)
    for (int y = 0; y < kBlockDim; ++y) {
      const float* r = p + padIndex<kH>(0, y, z);
      const int l = localIndex(0, y, z);
      const Row near = rmin(rmin(rmin(rabs(load(r)), rabs(load(r - 1))), rmin(rabs(load(r + 1)), rabs(load(r - sy)))),
                            rmin(rmin(rabs(load(r + sy)), rabs(load(r - sz))), rabs(load(r + sz))));
      const auto on = near < bg;
      int any = 0;
      for (int x = 0; x < kBlockDim; ++x) any |= on[x];
      if (!any) {  // the whole row is frozen
        if constexpr (Raw)
          store(out + l, Row{});
        else if (out != u)
          store(out + l, load(u + l));
        continue;
      }
      const Row f = load(fb + l);
      const Row sg = f < 0.0f ? Row{} + 1.0f : Row{} - 1.0f;  // +1 where F = -f_B > 0 (the front expands)
      const Row gx = upwind<Weno>(r, 1, invh, sg), gy = upwind<Weno>(r, sy, invh, sg),
                gz = upwind<Weno>(r, sz, invh, sg);
      const Row g2 = on ? gx * gx + gy * gy + gz * gz : Row{};
      Row L;
      for (int x = 0; x < kBlockDim; ++x) L[x] = f[x] * std::sqrt(g2[x]);  // scalar: sqrt sets errno
      speed = rmax(speed, on ? rabs(f) : Row{});
      if constexpr (Raw) {
        store(out + l, L);
      } else {
        const Row u0 = load(u + l);
        const Row v = rmin(rmax(alpha * u0 + beta * (load(r) + dt * L), Row{} - bg), Row{} + bg);
        store(out + l, on ? v : u0);
      }
    }
  float maxF = 0;
  for (int x = 0; x < kBlockDim; ++x) maxF = std::max(maxF, speed[x]);
  return maxF;
}

// out = clamp(u + dt k) for a whole block (the Euler step and the first TVD-RK stage).
[[gnu::always_inline]] inline void eulerBlockBody(const float* u, const float* k, float dt, float bg, float* out) {
  for (int l = 0; l < kBlockVoxels; l += kBlockDim)
    store(out + l, rmin(rmax(load(u + l) + dt * load(k + l), Row{} - bg), Row{} + bg));
}

// The kernels compiled twice, for AVX2 (one register per row) and for the baseline (SSE2, two), and
// chosen at run time. target("avx2") does not enable FMA, so both round alike and give the same bits.
template <bool Weno, bool Raw>
float stageBlockBase(const float* p, const float* fb, float bg, float invh, const float* u, float alpha, float beta,
                     float dt, float* out) {
  return stageBlockBody<Weno, Raw>(p, fb, bg, invh, u, alpha, beta, dt, out);
}
void eulerBlockBase(const float* u, const float* k, float dt, float bg, float* out) {
  eulerBlockBody(u, k, dt, bg, out);
}
#if defined(__x86_64__) || defined(__i386__)
#define LM_PDE_AVX2 1
template <bool Weno, bool Raw>
__attribute__((target("avx2"))) float stageBlockAvx2(const float* p, const float* fb, float bg, float invh,
                                                     const float* u, float alpha, float beta, float dt, float* out) {
  return stageBlockBody<Weno, Raw>(p, fb, bg, invh, u, alpha, beta, dt, out);
}
__attribute__((target("avx2"))) void eulerBlockAvx2(const float* u, const float* k, float dt, float bg, float* out) {
  eulerBlockBody(u, k, dt, bg, out);
}
bool haveAvx2() {
  static const bool yes = (__builtin_cpu_init(), __builtin_cpu_supports("avx2"));
  return yes;
}
#else
#define LM_PDE_AVX2 0
#endif

template <bool Weno, bool Raw>
float stageBlock(const float* p, const float* fb, float bg, float invh, const float* u, float alpha, float beta,
                 float dt, float* out) {
#if LM_PDE_AVX2
  if (haveAvx2()) return stageBlockAvx2<Weno, Raw>(p, fb, bg, invh, u, alpha, beta, dt, out);
#endif
  return stageBlockBase<Weno, Raw>(p, fb, bg, invh, u, alpha, beta, dt, out);
}

void eulerBlock(const float* u, const float* k, float dt, float bg, float* out) {
#if LM_PDE_AVX2
  if (haveAvx2()) return eulerBlockAvx2(u, k, dt, bg, out);
#endif
  eulerBlockBase(u, k, dt, bg, out);
}

// Max |f_B| at the zero crossings of phi on the lattice edges from the block's samples to their +x, +y,
// +z neighbours, with f_B interpolated linearly like the crossing itself: the distance of the front from
// S_B (to O(h^2) where f_B is smooth). Edges to the -x, -y, -z neighbours belong to those blocks.
// p: phi with halo H; q: f_B with halo 1. Row-vectorised like the stages; rows without a sign change in
// reach cost a few compares.
template <int H>
float frontBlock(const float* p, const float* q) {
  constexpr int sp[3] = {1, kPadded<H>, kPadded<H> * kPadded<H>};
  constexpr int sq[3] = {1, kP1, kP1 * kP1};
  Row m{};
  for (int z = 0; z < kBlockDim; ++z)
    for (int y = 0; y < kBlockDim; ++y) {
      const float* r = p + padIndex<H>(0, y, z);
      const float* f = q + padIndex<1>(0, y, z);
      const Row v = load(r), fv = load(f);
      for (int a = 0; a < 3; ++a) {
        const Row n = load(r + sp[a]);
        const auto cross = (v < 0.0f) != (n < 0.0f);
        int any = 0;
        for (int x = 0; x < kBlockDim; ++x) any |= cross[x];
        if (!any) continue;
        const Row t = v / (v - n);  // lanes without a crossing may divide by 0; they are not selected
        m = rmax(m, cross ? rabs(fv + t * (load(f + sq[a]) - fv)) : Row{});
      }
    }
  float out = 0;
  for (int x = 0; x < kBlockDim; ++x) out = std::max(out, m[x]);
  return out;
}

void gatherSpeed(const SdfGrid& g, int32_t s, const SpeedField& sp, float* q) {
  gatherHalo<1>(
      g, g.leafBlock(s), [&](int32_t t) { return sp.fb[size_t(t)]; }, 0.0f, 0.0f, q, Edge::Fill);
}

// Per-leaf stage buffers, left uninitialised (every stage writes a whole block before it is read).
struct StageBuffer {
  std::unique_ptr<Block[]> blocks;
  size_t size = 0, capacity = 0;
  void resize(size_t n) {
    if (n > capacity) {
      blocks.reset(new Block[n]);  // default-initialised: no zero fill
      capacity = n;
    }
    size = n;
  }
  Block& operator[](size_t s) { return blocks[s]; }
};
struct StepBuffers {
  StageBuffer k, phi1;  // L(phi0), later phi2; phi1
};

template <bool Weno>
double advanceImpl(SdfGrid& phi, TargetField& target, const SdfGrid* region, const PdeOptions& opt, double& time,
                   int& steps, double t1, double tolerance, int maxSteps) {
  const double h = phi.voxelSize();
  const float bg = phi.background(), invh = float(1 / h);
  const int every = reinitInterval(opt, phi.bandwidth());
  SpeedField sp;
  StepBuffers buf;
  auto prepare = [&] {
    buildSpeed(phi, target, region, sp);
    buf.k.resize(phi.leafCount());
    if (opt.time != TimeScheme::Euler) buf.phi1.resize(phi.leafCount());
  };
  prepare();
  const auto fromGrid = [&](int32_t t) { return phi.leaf(t).v; };
  const auto fromK = [&](int32_t t) { return buf.k[size_t(t)].v; };
  const auto fromPhi1 = [&](int32_t t) { return buf.phi1[size_t(t)].v; };
  // A later TVD-RK stage: out[s] = alpha phi0 + beta (src + dt L(src)) on every leaf s.
  const auto stage = [&](const auto& src, float alpha, float beta, float dt, const auto& out) {
    const int64_t nl = int64_t(phi.leafCount());
#pragma omp parallel for schedule(static)
    for (int64_t s = 0; s < nl; ++s) {
      float p[kP3];
      gatherHalo<kH>(phi, phi.leafBlock(int32_t(s)), src, bg, -bg, p, Edge::Clamp);
      stageBlock<Weno, false>(p, sp.fb[size_t(s)], bg, invh, phi.leaf(int32_t(s)).v, alpha, beta, dt, out(s));
    }
  };

  while (time < t1 && steps < maxSteps) {
    const int64_t nl = int64_t(phi.leafCount());
    // Stage 1, k = L(phi0), also yields the time step (max |F|) and the front's distance from S_B.
    float maxF = 0, front = 0;
#pragma omp parallel for schedule(static) reduction(max : maxF, front)
    for (int64_t s = 0; s < nl; ++s) {
      float p[kP3], q[kP13];
      gatherHalo<kH>(phi, phi.leafBlock(int32_t(s)), fromGrid, bg, -bg, p, Edge::Clamp);
      gatherSpeed(phi, int32_t(s), sp, q);
      maxF =
          std::max(maxF, stageBlock<Weno, true>(p, sp.fb[size_t(s)], bg, invh, nullptr, 0, 0, 0, buf.k[size_t(s)].v));
      front = std::max(front, frontBlock<kH>(p, q));
    }
    if (double(front) / h <= tolerance) break;
    if (!(maxF > 0)) {  // nothing can move
      time = t1;
      break;
    }
    double dt = opt.cfl * h / double(maxF);
    const bool last = time + dt >= t1;
    if (last) dt = t1 - time;
    const float dtf = float(dt);
    // phi1 = phi0 + dt k (in place for Euler)
    const bool euler = opt.time == TimeScheme::Euler;
#pragma omp parallel for schedule(static)
    for (int64_t s = 0; s < nl; ++s)
      eulerBlock(phi.leaf(int32_t(s)).v, buf.k[size_t(s)].v, dtf, bg,
                 euler ? phi.leaf(int32_t(s)).v : buf.phi1[size_t(s)].v);
    if (opt.time == TimeScheme::Rk2) {
      // phi = 1/2 phi0 + 1/2 (phi1 + dt L(phi1))
      stage(fromPhi1, 0.5f, 0.5f, dtf, [&](int64_t s) { return phi.leaf(int32_t(s)).v; });
    } else if (opt.time == TimeScheme::Rk3) {
      // phi2 = 3/4 phi0 + 1/4 (phi1 + dt L(phi1)), into k; then phi = 1/3 phi0 + 2/3 (phi2 + dt L(phi2))
      stage(fromPhi1, 0.75f, 0.25f, dtf, [&](int64_t s) { return buf.k[size_t(s)].v; });
      stage(fromK, 1.0f / 3.0f, 2.0f / 3.0f, dtf, [&](int64_t s) { return phi.leaf(int32_t(s)).v; });
    }
    time = last ? t1 : time + dt;
    ++steps;
    if (steps % every == 0) {
      reinitialise(phi);
      prepare();
    }
  }
  return time;
}

}  // namespace

PdeMorpher::PdeMorpher(SdfGrid phi, TargetField& target, const PdeOptions& opt, const SdfGrid* region)
    : phi_(std::move(phi)), target_(target), opt_(opt), region_(region) {
  if (!(opt_.cfl > 0) || !std::isfinite(opt_.cfl)) throw Error("cfl", "must be a positive number");
  if (opt_.reinitEvery < 1) throw Error("reinit_every", "must be at least 1");
  const SdfGrid& t = target_.grid();
  if (t.blockDims() != phi_.blockDims() || t.voxelSize() != phi_.voxelSize() || !(t.origin() == phi_.origin()))
    throw Error("morph", "internal: source and target lattices differ");
  if (region_ && (region_->blockDims() != phi_.blockDims() || region_->voxelSize() != phi_.voxelSize()))
    throw Error("morph", "internal: region lattice differs from the morph lattice");
  phi_.setLeaves(bandLeaves(phi_));
  target_.ensure(leafIds(phi_));
}

double PdeMorpher::advance(double t1, double tolerance, int maxSteps) {
  if (opt_.space == SpatialScheme::Weno5)
    return advanceImpl<true>(phi_, target_, region_, opt_, time_, steps_, t1, tolerance, maxSteps);
  return advanceImpl<false>(phi_, target_, region_, opt_, time_, steps_, t1, tolerance, maxSteps);
}

double PdeMorpher::frontDistanceVoxels() const {
  SpeedField sp;
  buildSpeed(phi_, target_, region_, sp);
  const int64_t nl = int64_t(phi_.leafCount());
  float m = 0;
#pragma omp parallel for schedule(static) reduction(max : m)
  for (int64_t s = 0; s < nl; ++s) {
    float p[kP13], q[kP13];
    gatherHalo<1>(phi_, int32_t(s), p);
    gatherSpeed(phi_, int32_t(s), sp, q);
    m = std::max(m, frontBlock<1>(p, q));
  }
  return double(m) / phi_.voxelSize();
}

}  // namespace lm::detail
