// Arrival-time morphing. With F = -f_B static, the front expands inside B and contracts outside it and
// never crosses S_B (F = 0 there), so each sample of A xor B changes side exactly once, at the time T the
// front reaches it: T = 0 on S_A and |grad T| = 1 / |f_B| (the level-set equation with a one-signed
// static speed is equivalent to this Eikonal equation; Osher & Sethian 1988, Sethian 1996). Samples where
// A and B agree never change. Parts of B\A not connected to A through B are never reached (T = inf),
// exactly as the time-stepping front never reaches them.
#include "morph_arrival.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "bucket_queue.h"
#include "fast_expm1.h"
#include "levelmorph/block_halo.h"

namespace lm::detail {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Blocks where the signs of A and B can differ: where either has a leaf, or their tiles disagree.
// Elsewhere both are tiles of one sign (|f_B| and |phi_A| at least the band), so every frame is that tile.
std::vector<int64_t> changingBlocks(const SdfGrid& a, const SdfGrid& b) {
  std::vector<int64_t> out;
  for (int64_t l = 0; l < int64_t(a.blockCount()); ++l) {
    const int32_t sa = a.slotLinear(l), sb = b.slotLinear(l);
    if (sa >= 0 || sb >= 0 || sa != sb) out.push_back(l);
  }
  return out;
}

// Upwind update in the variable U = e^{-T}. Near S_B the speed |f_B| goes to zero and T ~ -ln(distance)
// is singular, so a first-order update of T is badly wrong there; U is linear in the distance to a
// planar S_B and |grad U| = U / F (F = |f_B| in voxels) discretises exactly in that case. Given the
// upwind neighbours' U (largest first), solves sum_k (U_k - U)^2 = U^2 / F^2 with as many axes as are
// upwind of the result (Godunov), via the cancellation-free root U = Q / (S + sqrt(S^2 - A Q)).
double solveU(double u0, double u1, double u2, double speed) {
  // Sorted largest first by three compare-exchanges.
  if (u0 < u1) std::swap(u0, u1);
  if (u1 < u2) std::swap(u1, u2);
  if (u0 < u1) std::swap(u0, u1);
  if (u0 <= 0) return 0;
  const double inv2 = 1 / (speed * speed);
  double best = u0 / (1 + 1 / speed);  // one axis
  if (!(u1 > best)) return best;       // the next axis is not upwind of the current solution
  double sum = u0 + u1, sq = u0 * u0 + u1 * u1;
  double disc = sum * sum - (2 - inv2) * sq;
  if (disc < 0) return best;
  best = sq / (sum + std::sqrt(disc));
  if (!(u2 > best)) return best;
  sum += u2;
  sq += u2 * u2;
  disc = sum * sum - (3 - inv2) * sq;
  if (disc < 0) return best;
  best = sq / (sum + std::sqrt(disc));
  return best;
}

// The solved blocks as one flat array of samples with 6-neighbour steps across block faces.
struct FlatLattice {
  std::vector<int32_t> neighbour;  // [blocks * 6] index in sol.blocks of the -x,+x,-y,+y,-z,+z block, or -1
  std::vector<const float*> fb;    // [blocks] f_B of each block
  FlatLattice(const SdfGrid& g, const ArrivalSolution& sol, const TargetField& target)
      : neighbour(sol.blocks.size() * 6, -1), fb(sol.blocks.size()) {
    const Coord nb = g.blockDims();
    for (size_t n = 0; n < sol.blocks.size(); ++n) {
      fb[n] = target.block(sol.blocks[n]);
      const Coord b = g.blockCoord(sol.blocks[n]);
      for (int dir = 0; dir < 6; ++dir) {
        Coord c = b;
        c[dir / 2] += dir % 2 ? 1 : -1;
        if (c[dir / 2] >= 0 && c[dir / 2] < nb[dir / 2])
          neighbour[n * 6 + size_t(dir)] = sol.index[size_t(g.blockLinear(c))];
      }
    }
  }
  // The 6 neighbours of sample `id` (-x,+x,-y,+y,-z,+z), -1 outside the solved blocks.
  void neighbours(int64_t id, int64_t out[6]) const {
    const size_t block = size_t(id) / kBlockVoxels;
    const int local = int(id & (kBlockVoxels - 1));
    for (int axis = 0; axis < 3; ++axis) {
      const int c = (local >> (3 * axis)) & 7;
      const int64_t stride = int64_t(1) << (3 * axis);
      out[2 * axis] = c > 0 ? id - stride : across(block, 2 * axis, id + 7 * stride);
      out[2 * axis + 1] = c < 7 ? id + stride : across(block, 2 * axis + 1, id - 7 * stride);
    }
  }

 private:
  // The sample of the block beyond face `dir` at the local position of `wrapped` (same block, other face).
  int64_t across(size_t block, int dir, int64_t wrapped) const {
    const int32_t nbk = neighbour[block * 6 + size_t(dir)];
    return nbk < 0 ? -1 : int64_t(nbk) * kBlockVoxels + (wrapped & (kBlockVoxels - 1));
  }
};

// Fast marching of the samples of class k, seeded where u (= e^{-T}, in sol.time) is positive, in order
// of arrival. The bucket width is the least time the front needs to cross one sample at the class's
// highest speed (|grad T| >= 1 / (F sqrt 3) for the Godunov update in three axes), so a sample's
// update hardly ever depends on another of its bucket. A sample's class byte (sol.cls) gains bit
// kAccepted once the march of its class accepts it: one byte per neighbour test. The marches of the two
// classes share the bytes and write only their own samples' (relaxed atomics: a march reads the other
// class's bytes only to see that they are not its own); the bit is cleared after both are done.
constexpr uint8_t kAccepted = 8;

void march(const FlatLattice& flat, ArrivalSolution& sol, uint8_t k, double h) {
  static_assert(sizeof(Block) == kBlockVoxels * sizeof(float) && sizeof(sol.cls[0]) == kBlockVoxels);
  uint8_t* state = sol.cls.data()->data();  // the blocks' arrays are contiguous: index by sample id
  float* times = sol.time.data()->v;
  auto U = [&](int64_t id) -> float& { return times[id]; };
  auto st = [&](int64_t id) { return std::atomic_ref<uint8_t>(state[size_t(id)]).load(std::memory_order_relaxed); };
  auto speed = [&](int64_t id) {
    return std::fabs(double(flat.fb[size_t(id) / kBlockVoxels][id & (kBlockVoxels - 1)])) / h;
  };
  const int64_t count = int64_t(sol.time.size()) * kBlockVoxels;
  const uint8_t accepted = uint8_t(k | kAccepted);
  double fastest = 0;
  for (int64_t id = 0; id < count; ++id)
    if (st(id) == k) fastest = std::max(fastest, speed(id));
  if (fastest == 0) return;
  BucketQueue queue(std::log1p(1 / (fastest * std::sqrt(3.0))));
  for (int64_t id = 0; id < count; ++id)
    if (st(id) == k && U(id) > 0) queue.push(id, -std::log(double(U(id))));
  // U of an accepted neighbour of this march, or 0 (none, outside, another class, not yet accepted).
  auto upwind = [&](int64_t q) { return q >= 0 && st(q) == accepted ? double(U(q)) : 0.0; };
  int64_t id, next[6], around[6];
  while (queue.pop(id)) {
    if (st(id) != k) continue;  // an earlier entry of this sample was accepted
    std::atomic_ref<uint8_t>(state[size_t(id)]).store(accepted, std::memory_order_relaxed);
    flat.neighbours(id, next);
    for (int dir = 0; dir < 6; ++dir) {
      const int64_t nid = next[dir];
      if (nid < 0 || st(nid) != k) continue;  // outside, another class, or accepted
      // Earliest accepted neighbour per axis, within the same class (the front never crosses S_B).
      flat.neighbours(nid, around);
      const double un =
          solveU(std::max(upwind(around[0]), upwind(around[1])), std::max(upwind(around[2]), upwind(around[3])),
                 std::max(upwind(around[4]), upwind(around[5])), speed(nid));
      const float before = U(nid);
      if (float(un) > before) {
        U(nid) = float(un);
        // The pop reads U, so an entry is needed only where the earlier time moves to an earlier bucket.
        const double t = -std::log(un);
        if (before == 0 || queue.bucket(t) < queue.bucket(-std::log(double(before)))) queue.push(nid, t);
      }
    }
  }
}

// A sample's class from its side of S_A and f_B: it may change where A and B disagree, inside the region
// (if any) and off S_B.
SampleClass classOf(bool inA, float fb, const SdfGrid* region, const Coord& g) {
  const bool inB = fb < 0;
  if (inA == inB) return kFixed;
  const bool free = (!region || region->value(g) < 0) && fb != 0;
  return !free ? kFrozen : (inB ? kGrows : kShrinks);
}

// A block inside a tile of A whose six face neighbours are the same tile (or beyond the domain) has no
// sample next to S_A: its classes follow from f_B alone, without gathering A's halo (most solved blocks
// at fine lattices, where A xor B is many blocks thick). False if the block is not such a block.
bool classifyInsideATile(const SdfGrid& a, const TargetField& target, const SdfGrid* region, ArrivalSolution& sol,
                         size_t n, const Coord& b) {
  const int32_t slot = a.slot(b);
  if (slot >= 0) return false;
  for (int dir = 0; dir < 6; ++dir) {
    Coord q = b;
    q[dir / 2] += dir % 2 ? 1 : -1;
    if (q[dir / 2] >= 0 && q[dir / 2] < a.blockDims()[dir / 2] && a.slot(q) != slot) return false;
  }
  const bool inA = slot == SdfGrid::kInsideTile;
  const float* fbBlock = target.block(sol.blocks[n]);
  for (int l = 0; l < kBlockVoxels; ++l) {
    const Coord g{b.i * kBlockDim + (l & 7), b.j * kBlockDim + ((l >> 3) & 7), b.k * kBlockDim + (l >> 6)};
    sol.cls[n][size_t(l)] = classOf(inA, fbBlock[l], region, g);
    sol.time[n].v[l] = kInf;
  }
  return true;
}

// Classifies the samples of the solved blocks, and seeds those next to S_A with the time the front needs
// to get there (sol.time: +inf elsewhere).
void classify(const SdfGrid& a, const TargetField& target, const SdfGrid* region, ArrivalSolution& sol) {
  const size_t nb = sol.blocks.size();
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < int64_t(nb); ++n) {
    const Coord b = a.blockCoord(sol.blocks[size_t(n)]);
    if (classifyInsideATile(a, target, region, sol, size_t(n), b)) continue;
    float p[kPadded<1> * kPadded<1> * kPadded<1>];
    gatherHalo<1>(
        a, b, [&](int32_t t) { return a.leaf(t).v; }, a.background(), -a.background(), p, Edge::Clamp);
    const float* fbBlock = target.block(sol.blocks[size_t(n)]);
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x) {
          const int c = padIndex<1>(x, y, z), l = localIndex(x, y, z);
          const float fa = p[c], fb = fbBlock[l];
          const bool inA = fa < 0;
          const Coord g{b.i * kBlockDim + x, b.j * kBlockDim + y, b.k * kBlockDim + z};
          const SampleClass k = classOf(inA, fb, region, g);
          sol.cls[size_t(n)][size_t(l)] = k;
          sol.time[size_t(n)].v[l] = kInf;
          if (k != kGrows && k != kShrinks) continue;
          constexpr int sy = kPadded<1>, sz = kPadded<1> * kPadded<1>;
          const bool nextToSA = (p[c - 1] < 0) != inA || (p[c + 1] < 0) != inA || (p[c - sy] < 0) != inA ||
                                (p[c + sy] < 0) != inA || (p[c - sz] < 0) != inA || (p[c + sz] < 0) != inA;
          // Front at S_A, a distance |fa| away, moving at a speed that grows linearly with the distance
          // to S_B: it needs ln(1 + |fa| / |fb|) to get here (|fa| / |fb| to first order).
          if (nextToSA) sol.time[size_t(n)].v[l] = float(std::log1p(std::fabs(fa) / std::fabs(fb)));
        }
  }
}

// Whether any sample is frozen (only a region, or a sample exactly on S_B, makes one).
bool anyFrozen(const ArrivalSolution& sol) {
  for (const auto& block : sol.cls)
    for (uint8_t k : block)
      if (k == kFrozen) return true;
  return false;
}

// Marks fixed samples with a frozen 6-neighbour as pinned (see SampleClass). Outside the solved blocks
// A and B agree, so no neighbour there is frozen.
void pinNextToFrozen(const SdfGrid& a, ArrivalSolution& sol) {
  const size_t nb = sol.blocks.size();
  std::vector<uint8_t> pin(nb * kBlockVoxels, 0);
  const Coord dims = a.blockDims();
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < int64_t(nb); ++n) {
    const Coord b = a.blockCoord(sol.blocks[size_t(n)]);
    for (int l = 0; l < kBlockVoxels; ++l) {
      if (sol.cls[size_t(n)][size_t(l)] != kFixed) continue;
      const int c[3] = {l & 7, (l >> 3) & 7, l >> 6};
      for (int dir = 0; dir < 6 && !pin[size_t(n) * kBlockVoxels + size_t(l)]; ++dir) {
        const int axis = dir / 2, d = dir % 2 ? 1 : -1;
        int q[3] = {c[0], c[1], c[2]};
        q[axis] += d;
        int32_t m = int32_t(n);
        if (q[axis] < 0 || q[axis] >= kBlockDim) {
          Coord nbk = b;
          nbk[axis] += d;
          if (nbk[axis] < 0 || nbk[axis] >= dims[axis]) continue;
          m = sol.index[size_t(a.blockLinear(nbk))];
          if (m < 0) continue;
          q[axis] = (q[axis] + kBlockDim) % kBlockDim;
        }
        pin[size_t(n) * kBlockVoxels + size_t(l)] = sol.cls[size_t(m)][size_t(localIndex(q[0], q[1], q[2]))] == kFrozen;
      }
    }
  }
  for (size_t n = 0; n < nb; ++n)
    for (int l = 0; l < kBlockVoxels; ++l)
      if (pin[n * kBlockVoxels + size_t(l)]) sol.cls[n][size_t(l)] = kPinned;
}

}  // namespace

ArrivalSolution solveArrival(const SdfGrid& a, TargetField& target, const SdfGrid* region) {
  ArrivalSolution sol;
  sol.region = region;
  sol.blocks = changingBlocks(a, target.grid());
  target.ensure(sol.blocks);
  sol.index.assign(a.blockCount(), -1);
  for (size_t n = 0; n < sol.blocks.size(); ++n) sol.index[size_t(sol.blocks[n])] = int32_t(n);
  const size_t nb = sol.blocks.size();
  sol.time.resize(nb);
  sol.cls.resize(nb);
  const double h = a.voxelSize();
  classify(a, target, region, sol);
  if (anyFrozen(sol)) pinNextToFrozen(a, sol);

  // Fast marching in order of arrival, in U = e^{-T}, with the times held in sol.time (as U while
  // marching). The growing and the shrinking samples never meet (the front does not cross S_B), so the
  // two classes march independently, in parallel. Each march is sequential and pops in a fixed order,
  // so the result does not depend on the thread count.
  const FlatLattice flat(a, sol, target);
  const int64_t count = int64_t(nb) * kBlockVoxels;
#pragma omp parallel for schedule(static)
  for (int64_t id = 0; id < count; ++id) {
    float& v = sol.time[size_t(id / kBlockVoxels)].v[id % kBlockVoxels];
    v = v < kInf ? std::exp(-v) : 0.0f;
  }
  static_assert(sizeof(sol.cls[0]) == kBlockVoxels);
  const uint8_t classes[2] = {kGrows, kShrinks};
#pragma omp parallel for schedule(dynamic, 1)
  for (int c = 0; c < 2; ++c) march(flat, sol, classes[c], h);
  size_t changing = 0, unreachable = 0;  // integer sums: the same for any thread count
#pragma omp parallel for schedule(static) reduction(+ : changing, unreachable)
  for (int64_t id = 0; id < count; ++id) {
    float& v = sol.time[size_t(id / kBlockVoxels)].v[id % kBlockVoxels];
    uint8_t& c = sol.cls[size_t(id / kBlockVoxels)][size_t(id % kBlockVoxels)];
    const uint8_t k = c &= uint8_t(~kAccepted);
    if (k == kGrows || k == kShrinks) {
      ++changing;
      if (!(v > 0)) ++unreachable;
    }
    v = v > 0 ? -std::log(v) : kInf;
  }
  sol.changing = changing;
  sol.unreachable = unreachable;
  cutBlocks(a, target, sol);
  return sol;
}

namespace {

// Whether sample s of block b counts in the measures: inside the region, or everywhere without one.
bool inRegion(const SdfGrid* region, const Coord& b, int s) {
  if (!region) return true;
  const int32_t slot = region->slot(b);
  return slot >= 0 ? region->leaf(slot).v[s] < 0 : slot == SdfGrid::kInsideTile;
}

// A's value at sample s of the block in `slot` (a leaf, or a tile's +-band).
float sampleOf(const SdfGrid& a, int32_t slot, int s) {
  const float bg = a.background();
  return slot >= 0 ? a.leaf(slot).v[s] : (slot == SdfGrid::kInsideTile ? -bg : bg);
}

// Where A and B agree, the bound the frame starts from: the union's distance outside, the
// intersection's inside (A n B <= frame <= A u B).
float boundOf(float vA, float fb) { return vA < 0 ? std::max(vA, fb) : std::min(vA, fb); }

// A frame time: split into float parts so that T - t is taken in float without losing t's low bits,
// the fixed samples' relaxation factor e^{-t}, and the range T - t is clamped to before e^x - 1
// (e^30 times a distance is beyond any band; below -80 it is -1 in float). The range is data rather than
// literals in the loop because, given constant bounds, the compiler duplicates the loop body for the
// clamped paths and stops vectorising it: build a FrameTime outside the parallel loops and pass it in.
struct FrameTime {
  float hi, lo, decay, minGap = -80.0f, maxGap = 30.0f;
  explicit FrameTime(double t) : hi(float(t)), lo(float(t - double(float(t)))), decay(float(std::exp(-t))) {}
};

// The value of a sample in the frame at time t, given A's value there. Branch-free, so that the loop over
// a block's samples vectorises.
[[gnu::always_inline]] inline float frameValue(uint8_t k, float T, float vA, float fb, const FrameTime& t, float bg) {
  // Fixed: the frame starts from the bound u (boundOf). Between such a sample and S_B the frame's surface
  // may run through a sliver of A xor B thinner than a voxel, with no sample to carry an arrival time;
  // by the same exponential law its gap to S_B shrinks as e^{-t}, so the distance is
  // f_B + (u - f_B) e^{-t}: u at t = 0, f_B (the target's own value) as the morph converges.
  const float u = boundOf(vA, fb);
  const float relaxed = std::clamp(fb + (u - fb) * t.decay, std::min(u, fb), std::max(u, fb));  // no rounding past them
  // Changing: with speed equal to the distance to S_B the front's gap to S_B along the normal decays as
  // e^{-t}, so a sample at |f_B| from S_B reached at time T is (e^{T-t} - 1) |f_B| from the front at time
  // t (exact for a planar S_B; (T - t) |f_B| to first order near the front).
  // One select per statement, and the clamps spelt out: nested conditionals keep the compiler from
  // turning them into vector selects.
  float x = (T - t.hi) - t.lo;
  x = x < t.minGap ? t.minGap : x;
  x = x > t.maxGap ? t.maxGap : x;
  const float gap = expm1Fast(x) * std::fabs(fb);
  const float front = k == kGrows ? gap : -gap;
  const float fixedOrFront = k == kPinned ? u : front;
  float v = k == kFixed ? relaxed : fixedOrFront;
  v = v < -bg ? -bg : v;
  v = v > bg ? bg : v;
  // Frozen samples, and changing ones the front never reaches, keep A's value.
  const bool keepsA = (k == kFrozen) | ((T == kInf) & ((k == kGrows) | (k == kShrinks)));
  return keepsA ? vA : v;
}

// When the whole block is a tile (every value at +bg or at -bg) and its samples on each side of S_B,
// from the closed forms of frameValue: a growing sample sits at +bg until T - ln(1 + bg/F) and at -bg
// from T - ln(1 - bg/F) on (F = |f_B| > bg); a shrinking one the other way round. The windows are
// shrunk by a margin so rounding can only make a block be computed that then compacts to the tile.
BlockCut cutOf(const SdfGrid& a, const Coord& b, const uint8_t* cls, const float* T, const float* fb,
               const SdfGrid* region) {
  constexpr float kMargin = 1e-4f;
  const float bg = a.background();
  BlockCut c;
  bool canOut = true, canIn = true;
  const int32_t slot = a.slot(b);
  const FrameTime atStart(0.0);
  for (int s = 0; s < kBlockVoxels; ++s) {
    const double f = std::fabs(double(fb[s]));
    if (!inRegion(region, b, s)) {
    } else if (fb[s] < 0) {
      ++c.inB;
      c.wInB += f;
    } else {
      ++c.outB;
      c.wOutB += f;
    }
    const float vA = sampleOf(a, slot, s);
    if (cls[s] == kFixed || cls[s] == kPinned || cls[s] == kFrozen || T[s] == kInf) {
      const float v = frameValue(cls[s], T[s], vA, fb[s], atStart, bg);  // the bound at t = 0 (u)
      canOut &= v >= bg;
      canIn &= v <= -bg;
      continue;
    }
    const float before = float(double(T[s]) - std::log1p(bg / f)) - kMargin;
    const float after = f > bg ? float(double(T[s]) - std::log1p(-bg / f)) + kMargin : kInf;
    if (cls[s] == kGrows) {
      c.outHi = std::min(c.outHi, before);
      c.inLo = std::max(c.inLo, after);
    } else {
      c.inHi = std::min(c.inHi, before);
      c.outLo = std::max(c.outLo, after);
    }
  }
  if (!canOut) c.outLo = kInf;
  if (!canIn) c.inLo = kInf;
  return c;
}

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
  const float* fb = target.block(l);
  const uint8_t* k = sol.cls[n].data();
  const float* T = sol.time[n].v;
#pragma omp simd
  for (int s = 0; s < kBlockVoxels; ++s) v[s] = frameValue(k[s], T[s], vA[s], fb[s], ft, bg);
  int64_t count = 0;
  double sum = 0;  // the order of this sum is fixed by the code, not by the thread count
  if (!sol.region) {
    // The count vectorises; the sum of |f_B| stays in sample order, so that M does not depend on the
    // vector width either, and is skipped where nothing differs (most blocks).
    int32_t n32 = 0;
#pragma omp simd reduction(+ : n32)
    for (int s = 0; s < kBlockVoxels; ++s) n32 += int32_t(v[s] < 0) ^ int32_t(fb[s] < 0);
    count = n32;
    for (int s = 0; s < kBlockVoxels && n32 > 0; ++s)
      if ((v[s] < 0) != (fb[s] < 0)) sum += std::fabs(double(fb[s]));
  } else {
    const Coord bc = a.blockCoord(l);
    for (int s = 0; s < kBlockVoxels; ++s) {
      const bool d = (v[s] < 0) != (fb[s] < 0) && inRegion(sol.region, bc, s);
      count += d;
      sum += d ? std::fabs(double(fb[s])) : 0.0;
    }
  }
  differ = count;
  weighted = sum;
}

}  // namespace

void cutBlocks(const SdfGrid& a, const TargetField& target, ArrivalSolution& sol) {
  const int64_t nb = int64_t(sol.blocks.size());
  sol.cut.resize(size_t(nb));
  std::vector<uint8_t> constant(size_t(nb), 0);
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < nb; ++n) {
    const uint8_t* k = sol.cls[size_t(n)].data();
    const float* T = sol.time[size_t(n)].v;
    BlockCut& c = sol.cut[size_t(n)];
    c = cutOf(a, a.blockCoord(sol.blocks[size_t(n)]), k, T, target.block(sol.blocks[size_t(n)]), sol.region);
    // The block is the same in every frame when no sample changes side and every fixed sample already
    // holds f_B (its bound u equals f_B up to the band's clamp).
    const int32_t slot = a.slot(a.blockCoord(sol.blocks[size_t(n)]));
    const float* fb = target.block(sol.blocks[size_t(n)]);
    const float bg = a.background();
    bool still = true;
    for (int s = 0; s < kBlockVoxels && still; ++s) {
      if (k[s] == kPinned) {
        still = true;
      } else if (k[s] == kFixed) {
        still = std::clamp(boundOf(sampleOf(a, slot, s), fb[s]), -bg, bg) == std::clamp(fb[s], -bg, bg);
      } else {
        still = !((k[s] == kGrows || k[s] == kShrinks) && T[s] != kInf);
      }
    }
    const bool alwaysTile = (c.outLo == -kInf && c.outHi == kInf) || (c.inLo == -kInf && c.inHi == kInf);
    constant[size_t(n)] = still && !alwaysTile;
  }
  // Such blocks near S_A or S_B are computed once here and copied into every frame.
  sol.constSlot.assign(size_t(nb), -1);
  int32_t slots = 0;
  for (int64_t n = 0; n < nb; ++n)
    if (constant[size_t(n)]) sol.constSlot[size_t(n)] = slots++;
  sol.constValues.resize(size_t(slots));
  sol.constDiffer.resize(size_t(slots));
  sol.constWeighted.resize(size_t(slots));
  const FrameTime atStart(0.0);
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < nb; ++n)
    if (const int32_t c = sol.constSlot[size_t(n)]; c >= 0)
      blockValues(a, target, sol, size_t(n), atStart, sol.constValues[size_t(c)].v, sol.constDiffer[size_t(c)],
                  sol.constWeighted[size_t(c)]);
}

SdfGrid arrivalFrame(const SdfGrid& a, const TargetField& target, const ArrivalSolution& sol, double t,
                     FrameCounts* counts) {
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
    } else if (const int32_t cs = sol.constSlot[size_t(n)]; cs >= 0) {
      std::copy(sol.constValues[size_t(cs)].v, sol.constValues[size_t(cs)].v + kBlockVoxels, v);
      differ[size_t(n)] = sol.constDiffer[size_t(cs)];
      weighted[size_t(n)] = sol.constWeighted[size_t(cs)];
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
  f.adoptLeaves(std::move(leaves), std::move(values));
  return f;
}

}  // namespace lm::detail
