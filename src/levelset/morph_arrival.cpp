// Arrival-time morphing. With F = -f_B static, the front expands inside B and contracts outside it and
// never crosses S_B (F = 0 there), so each sample of A xor B changes side exactly once, at the time T the
// front reaches it: T = 0 on S_A and |grad T| = 1 / |f_B| (the level-set equation with a one-signed
// static speed is equivalent to this Eikonal equation; Osher & Sethian 1988, Sethian 1996). Samples where
// A and B agree never change. Parts of B\A not connected to A through B are never reached (T = inf),
// exactly as the time-stepping front never reaches them.
#include "morph_arrival.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "levelmorph/block_halo.h"

namespace lm::detail {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Blocks where the signs of A and B can differ, and a one-block margin (the frames' narrow band).
std::vector<int64_t> changingBlocks(const SdfGrid& a, const SdfGrid& b) {
  // bit 1: A and B may differ in this block; bit 2: keep it (it or a neighbour has bit 1).
  std::vector<uint8_t> mark(a.blockCount(), 0);
  for (int64_t l = 0; l < int64_t(a.blockCount()); ++l) {
    const int32_t sa = a.slotLinear(l), sb = b.slotLinear(l);
    if (sa >= 0 || sb >= 0 || sa != sb) mark[size_t(l)] = 1;
  }
  const Coord nb = a.blockDims();
  for (int64_t l = 0; l < int64_t(mark.size()); ++l) {
    if (!(mark[size_t(l)] & 1)) continue;
    const Coord c = a.blockCoord(l);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Coord n{c.i + dx, c.j + dy, c.k + dz};
          if (n.i >= 0 && n.j >= 0 && n.k >= 0 && n.i < nb.i && n.j < nb.j && n.k < nb.k) mark[size_t(a.blockLinear(n))] |= 2;
        }
  }
  std::vector<int64_t> out;
  for (size_t l = 0; l < mark.size(); ++l)
    if (mark[l] & 2) out.push_back(int64_t(l));
  return out;
}

// Upwind update in the variable U = e^{-T}. Near S_B the speed |f_B| goes to zero and T ~ -ln(distance)
// is singular, so a first-order update of T is badly wrong there; U is linear in the distance to a
// planar S_B and |grad U| = U / F (F = |f_B| in voxels) discretises exactly in that case. Given the
// upwind neighbours' U (largest first), solves sum_k (U_k - U)^2 = U^2 / F^2 with as many axes as are
// upwind of the result (Godunov), via the cancellation-free root U = Q / (S + sqrt(S^2 - A Q)).
double solveU(double u[3], double speed) {
  std::sort(u, u + 3, std::greater<double>());
  if (u[0] <= 0) return 0;
  const double inv2 = 1 / (speed * speed);
  double best = u[0] / (1 + 1 / speed);  // one axis
  double sum = u[0], sq = u[0] * u[0];
  for (int k = 2; k <= 3; ++k) {
    if (!(u[k - 1] > best)) break;  // the next axis is not upwind of the current solution
    sum += u[k - 1];
    sq += u[k - 1] * u[k - 1];
    const double a = k - inv2, disc = sum * sum - a * sq;
    if (disc < 0) break;
    best = sq / (sum + std::sqrt(disc));
  }
  return best;
}

// The solved blocks as one flat array of samples with 6-neighbour steps across block faces.
struct FlatLattice {
  std::vector<int32_t> neighbour;   // [blocks * 6] index in sol.blocks of the -x,+x,-y,+y,-z,+z block, or -1
  std::vector<const float*> fb;     // [blocks] f_B of each block
  FlatLattice(const SdfGrid& g, const ArrivalSolution& sol, const TargetField& target)
      : neighbour(sol.blocks.size() * 6, -1), fb(sol.blocks.size()) {
    const Coord nb = g.blockDims();
    for (size_t n = 0; n < sol.blocks.size(); ++n) {
      fb[n] = target.block(sol.blocks[n]);
      const Coord b = g.blockCoord(sol.blocks[n]);
      for (int dir = 0; dir < 6; ++dir) {
        Coord c = b;
        c[dir / 2] += dir % 2 ? 1 : -1;
        if (c[dir / 2] >= 0 && c[dir / 2] < nb[dir / 2]) neighbour[n * 6 + size_t(dir)] = sol.index[size_t(g.blockLinear(c))];
      }
    }
  }
  // The sample next to `id` in direction dir (0..5 = -x,+x,-y,+y,-z,+z), or -1 outside the solved blocks.
  int64_t step(int64_t id, int dir) const {
    const int64_t block = id / kBlockVoxels;
    const int local = int(id % kBlockVoxels);
    const int axis = dir / 2, shift = 3 * axis;
    const int c = (local >> shift) & 7;
    const int d = dir % 2 ? 1 : -1;
    if (c + d >= 0 && c + d < kBlockDim) return id + d * (1 << shift);
    const int32_t nbk = neighbour[size_t(block) * 6 + size_t(dir)];
    if (nbk < 0) return -1;
    const int wrapped = local + (d > 0 ? -7 : 7) * (1 << shift);
    return int64_t(nbk) * kBlockVoxels + wrapped;
  }
};


}  // namespace

ArrivalSolution solveArrival(const SdfGrid& a, TargetField& target, const SdfGrid* region) {
  ArrivalSolution sol;
  sol.blocks = changingBlocks(a, target.grid());
  target.ensure(sol.blocks);
  sol.index.assign(a.blockCount(), -1);
  for (size_t n = 0; n < sol.blocks.size(); ++n) sol.index[size_t(sol.blocks[n])] = int32_t(n);
  const size_t nb = sol.blocks.size();
  sol.time.resize(nb);
  sol.cls.resize(nb);
  const double h = a.voxelSize();

  // Classify samples, and seed those next to S_A with the time the front needs to get there.
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < int64_t(nb); ++n) {
    const Coord b = a.blockCoord(sol.blocks[size_t(n)]);
    float p[kPadded<1> * kPadded<1> * kPadded<1>];
    gatherHalo<1>(a, b, [&](int32_t t) { return a.leaf(t).v; }, a.background(), -a.background(), p, Edge::Clamp);
    const float* fbBlock = target.block(sol.blocks[size_t(n)]);
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x) {
          const int c = padIndex<1>(x, y, z), l = localIndex(x, y, z);
          const float fa = p[c], fb = fbBlock[l];
          const bool inA = fa < 0, inB = fb < 0;
          const Coord g{b.i * kBlockDim + x, b.j * kBlockDim + y, b.k * kBlockDim + z};
          const bool free = inA != inB && (!region || region->value(g) < 0) && fb != 0;
          sol.cls[size_t(n)][size_t(l)] = inA == inB ? kFixed : (!free ? kFrozen : (inB ? kGrows : kShrinks));
          sol.time[size_t(n)].v[l] = kInf;
          if (!free) continue;
          constexpr int sy = kPadded<1>, sz = kPadded<1> * kPadded<1>;
          const bool nextToSA = (p[c - 1] < 0) != inA || (p[c + 1] < 0) != inA || (p[c - sy] < 0) != inA ||
                                (p[c + sy] < 0) != inA || (p[c - sz] < 0) != inA || (p[c + sz] < 0) != inA;
          // Front at S_A, a distance |fa| away, moving at a speed that grows linearly with the distance
          // to S_B: it needs ln(1 + |fa| / |fb|) to get here (|fa| / |fb| to first order).
          if (nextToSA) sol.time[size_t(n)].v[l] = float(std::log1p(std::fabs(fa) / std::fabs(fb)));
        }
  }

  // Fast marching in order of arrival, in U = e^{-T} (largest U first); ties broken by sample id, so
  // the order is deterministic. Samples are ids blockIndex * 512 + local; `step` moves to a 6-neighbour
  // through a precomputed table of neighbouring solved blocks.
  const FlatLattice flat(a, sol, target);
  std::vector<double> U(nb * kBlockVoxels, 0.0);
  std::vector<uint8_t> done(nb * kBlockVoxels, 0);
  auto cls = [&](int64_t id) { return sol.cls[size_t(id / kBlockVoxels)][size_t(id % kBlockVoxels)]; };
  struct Entry {
    double u;
    int64_t id;
    bool operator<(const Entry& o) const { return u != o.u ? u < o.u : id > o.id; }
  };
  std::priority_queue<Entry> heap;
  for (int64_t id = 0; id < int64_t(nb * kBlockVoxels); ++id) {
    if (cls(id) == kGrows || cls(id) == kShrinks) ++sol.changing;
    const float t0 = sol.time[size_t(id / kBlockVoxels)].v[id % kBlockVoxels];
    if (t0 < kInf) {
      U[size_t(id)] = std::exp(-double(t0));
      heap.push({U[size_t(id)], id});
    }
  }
  while (!heap.empty()) {
    const Entry e = heap.top();
    heap.pop();
    if (done[size_t(e.id)] || e.u < U[size_t(e.id)]) continue;
    done[size_t(e.id)] = 1;
    const uint8_t k = cls(e.id);
    for (int dir = 0; dir < 6; ++dir) {
      const int64_t nid = flat.step(e.id, dir);
      if (nid < 0 || done[size_t(nid)] || cls(nid) != k) continue;
      // Earliest accepted neighbour per axis, within the same class (the front never crosses S_B).
      double u[3];
      for (int ax = 0; ax < 3; ++ax) {
        u[ax] = 0;
        for (int side = 0; side < 2; ++side) {
          const int64_t q = flat.step(nid, 2 * ax + side);
          if (q >= 0 && done[size_t(q)] && cls(q) == k) u[ax] = std::max(u[ax], U[size_t(q)]);
        }
      }
      const double speed = std::fabs(double(flat.fb[size_t(nid / kBlockVoxels)][nid % kBlockVoxels])) / h;
      const double un = solveU(u, speed);
      if (un > U[size_t(nid)]) {
        U[size_t(nid)] = un;
        heap.push({un, nid});
      }
    }
  }
  for (int64_t id = 0; id < int64_t(nb * kBlockVoxels); ++id) {
    const double u = U[size_t(id)];
    sol.time[size_t(id / kBlockVoxels)].v[id % kBlockVoxels] = u > 0 ? float(-std::log(u)) : kInf;
    if ((cls(id) == kGrows || cls(id) == kShrinks) && !(u > 0)) ++sol.unreachable;
  }
  return sol;
}

SdfGrid arrivalFrame(const SdfGrid& a, const TargetField& target, const ArrivalSolution& sol, double t) {
  SdfGrid f = a;
  std::vector<int64_t> leaves = sol.blocks;
  for (size_t s = 0; s < a.leafCount(); ++s) leaves.push_back(a.leafLinear(int32_t(s)));
  std::sort(leaves.begin(), leaves.end());
  leaves.erase(std::unique(leaves.begin(), leaves.end()), leaves.end());
  f.setLeaves(leaves);
  const float bg = f.background();
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < int64_t(sol.blocks.size()); ++n) {
    const int64_t l = sol.blocks[size_t(n)];
    float* v = f.leaf(f.slotLinear(l)).v;
    const float* fb = target.block(l);
    for (int s = 0; s < kBlockVoxels; ++s) {
      const uint8_t k = sol.cls[size_t(n)][size_t(s)];
      const float T = sol.time[size_t(n)].v[s];
      if (k == kFixed) {
        // A n B <= frame <= A u B, so where A and B agree the frame's distance is bounded by theirs:
        // take the union's distance outside and the intersection's inside. Next to S_B this is what
        // lets the frame's surface close onto the target instead of staying pinned to S_A's values.
        v[s] = v[s] < 0 ? std::max(v[s], fb[s]) : std::min(v[s], fb[s]);
        v[s] = std::clamp(v[s], -bg, bg);
        continue;
      }
      if (k == kFrozen || T == kInf) continue;  // keeps A's value
      // Distance to the front: with speed equal to the distance to S_B the front's gap to S_B along the
      // normal decays as e^{-t}, so a sample at |f_B| from S_B reached at time T is (e^{T-t} - 1) |f_B|
      // from the front at time t (exact for a planar S_B; (T - t) |f_B| to first order near the front).
      const double togo = std::expm1(std::min(double(T) - t, 30.0)) * std::fabs(double(fb[s]));
      const double d = k == kGrows ? togo : -togo;
      v[s] = float(std::clamp(d, -double(bg), double(bg)));
    }
  }
  f.compact();  // most of the changing region lies beyond the band of this frame
  return f;
}

}  // namespace lm::detail
