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

#include "arrival_frame_value.h"
#include "bucket_queue.h"
#include "levelmorph/block_halo.h"
#include "levelmorph/error.h"
#include "morph_metrics.h"

namespace lm::detail {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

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

// The code of U = e^{-T} against base u (see CodeBlock): rounded to the nearest step, and kept below 1 / delta
// so that 1 - c delta stays positive.
uint16_t encode(double U, double u, double delta) {
  const double top = std::min(double(kMaxCode), std::ceil(1 / delta) - 1);
  return uint16_t(std::clamp(std::round((1 - U / u) / delta), 0.0, top));
}

double decode(uint16_t c, double u, double delta) { return c == kNever ? 0.0 : u * (1 - double(c) * delta); }

// The solved blocks as one flat array of samples with 6-neighbour steps across block faces, and the
// speed |f_B| of a sample: from the target's cache (meshes), or computed where it is read (analytic
// targets: a few evaluations per sample cost less than 4 bytes per sample held through the march).
struct FlatLattice {
  std::vector<int32_t> neighbour;  // [blocks * 6] index in sol.blocks of the -x,+x,-y,+y,-z,+z block, or -1
  std::vector<Coord> first;        // [blocks] the block's first sample
  std::vector<const float*> fb;    // [blocks] the target's cached f_B, or nullptr
  const TargetField& target;
  double h;
  FlatLattice(const SdfGrid& g, const ArrivalSolution& sol, const TargetField& t)
      : neighbour(sol.blocks.size() * 6, -1),
        first(sol.blocks.size()),
        fb(sol.blocks.size()),
        target(t),
        h(g.voxelSize()) {
    const Coord nb = g.blockDims();
    for (size_t n = 0; n < sol.blocks.size(); ++n) {
      fb[n] = target.block(sol.blocks[n]);
      const Coord b = g.blockCoord(sol.blocks[n]);
      first[n] = Coord{b.i * kBlockDim, b.j * kBlockDim, b.k * kBlockDim};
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
  // |f_B| at sample `id`, in voxels.
  double speed(int64_t id) const {
    const size_t block = size_t(id) / kBlockVoxels;
    const int l = int(id & (kBlockVoxels - 1));
    if (fb[block]) return std::fabs(double(fb[block][l])) / h;
    const Coord& f = first[block];
    return std::fabs(double(target.sample(Coord{f.i + (l & 7), f.j + ((l >> 3) & 7), f.k + (l >> 6)}))) / h;
  }

 private:
  // The sample of the block beyond face `dir` at the local position of `wrapped` (same block, other face).
  int64_t across(size_t block, int dir, int64_t wrapped) const {
    const int32_t nbk = neighbour[block * 6 + size_t(dir)];
    return nbk < 0 ? -1 : int64_t(nbk) * kBlockVoxels + (wrapped & (kBlockVoxels - 1));
  }
};

// What the solve holds only while it runs: a class byte per sample, and each class's highest speed.
struct Marching {
  std::vector<std::array<uint8_t, kBlockVoxels>, UninitialisedAllocator<std::array<uint8_t, kBlockVoxels>>> cls;
  double fastest[2] = {0, 0};  // voxels, grows and shrinks
};

// Fast marching of the samples of class k, seeded where they hold a code, in order of arrival. The
// bucket width is the least time the front needs to cross one sample at the class's highest speed
// (|grad T| >= 1 / (F sqrt 3) for the Godunov update in three axes), so a sample's update hardly ever
// depends on another of its bucket. A sample's class byte gains bit kAccepted once the march of its
// class accepts it: one byte per neighbour test. The marches of the two classes share the bytes and write
// only their own samples' (relaxed atomics: a march reads the other class's bytes only to see that they
// are not its own), and each writes only its own base in a block's scale; the bit is cleared after both
// are done.
constexpr uint8_t kAccepted = 8;

void march(const FlatLattice& flat, Marching& m, ArrivalSolution& sol, uint8_t k) {
  static_assert(sizeof(CodeBlock) == kBlockVoxels * sizeof(uint16_t) && sizeof(m.cls[0]) == kBlockVoxels);
  const int ki = k == kGrows ? 0 : 1;
  uint8_t* state = m.cls.data()->data();  // the blocks' arrays are contiguous: index by sample id
  uint16_t* code = sol.code.data()->data();
  auto st = [&](int64_t id) { return std::atomic_ref<uint8_t>(state[size_t(id)]).load(std::memory_order_relaxed); };
  auto scaleOf = [&](int64_t id) -> BlockScale& { return sol.scale[size_t(id) / kBlockVoxels]; };
  auto U = [&](int64_t id) {
    const BlockScale& s = scaleOf(id);
    return decode(code[id], s.base[ki], s.delta);
  };
  if (m.fastest[ki] == 0) return;
  const double width = std::log1p(1 / (m.fastest[ki] * std::sqrt(3.0))), slack = std::exp(width);
  const int64_t count = int64_t(sol.code.size()) * kBlockVoxels;
  BucketQueue queue(width);
  for (int64_t id = 0; id < count; ++id)
    if (st(id) == k && code[id] != kNever) queue.push(id, -std::log(U(id)));
  const uint8_t accepted = uint8_t(k | kAccepted);
  // U of an accepted neighbour of this march, or 0 (none, outside, another class, not yet accepted).
  auto upwind = [&](int64_t q) { return q >= 0 && st(q) == accepted ? U(q) : 0.0; };
  int64_t id, next[6], around[6];
  while (queue.pop(id)) {
    if (st(id) != k) continue;  // an earlier entry of this sample was accepted
    std::atomic_ref<uint8_t>(state[size_t(id)]).store(accepted, std::memory_order_relaxed);
    const double uid = U(id);
    flat.neighbours(id, next);
    for (int dir = 0; dir < 6; ++dir) {
      const int64_t nid = next[dir];
      if (nid < 0 || st(nid) != k) continue;  // outside, another class, or accepted
      // Earliest accepted neighbour per axis, within the same class (the front never crosses S_B).
      flat.neighbours(nid, around);
      const double un =
          solveU(std::max(upwind(around[0]), upwind(around[1])), std::max(upwind(around[2]), upwind(around[3])),
                 std::max(upwind(around[4]), upwind(around[5])), flat.speed(nid));
      BlockScale& s = scaleOf(nid);
      // The class's first time in this block: every sample it reaches there is accepted after `id`, and
      // the queue pops buckets in order, so their times are at least T(id) - width.
      if (s.base[ki] == 0) s.base[ki] = std::nextafter(float(std::min(1.0, uid * slack)), 2.0f);
      const uint16_t before = code[nid], c = encode(un, s.base[ki], s.delta);
      if (c < before) {
        code[nid] = c;
        // The pop reads the code, so an entry is needed only where the earlier time moves to an earlier bucket.
        const double t = -std::log(U(nid));
        if (before == kNever || queue.bucket(t) < queue.bucket(-std::log(decode(before, s.base[ki], s.delta))))
          queue.push(nid, t);
      }
    }
  }
}

// A sample's class from its side of S_A and f_B: it may change where A and B disagree, inside the region
// (if any) and off S_B.
SampleClass sideClass(bool inA, float fb, const SdfGrid* region, const Coord& g) {
  const bool inB = fb < 0;
  if (inA == inB) return kFixed;
  const bool free = (!region || region->value(g) < 0) && fb != 0;
  return !free ? kFrozen : (inB ? kGrows : kShrinks);
}

// The block's code step, and its classes' highest speeds into `fastest`.
void scaleBlock(const float* fb, const uint8_t* cls, double h, ArrivalSolution& sol, size_t n, double& fastGrows,
                double& fastShrinks) {
  double most = 0;
  for (int l = 0; l < kBlockVoxels; ++l) {
    const double f = std::fabs(double(fb[l])) / h;
    most = std::max(most, f);
    if (cls[l] == kGrows) fastGrows = std::max(fastGrows, f);
    if (cls[l] == kShrinks) fastShrinks = std::max(fastShrinks, f);
  }
  sol.scale[n] = BlockScale{};
  sol.scale[n].delta = float(kCodeStep / std::max(1.0, most));
}

// A block inside a tile of A whose six face neighbours are the same tile (or beyond the domain) has no
// sample next to S_A: its classes follow from f_B alone, without gathering A's halo (most solved blocks
// at fine lattices, where A xor B is many blocks thick). False if the block is not such a block.
bool classifyInsideATile(const SdfGrid& a, const float* fb, const SdfGrid* region, Marching& m, ArrivalSolution& sol,
                         size_t n, const Coord& b) {
  const int32_t slot = a.slot(b);
  if (slot >= 0) return false;
  for (int dir = 0; dir < 6; ++dir) {
    Coord q = b;
    q[dir / 2] += dir % 2 ? 1 : -1;
    if (q[dir / 2] >= 0 && q[dir / 2] < a.blockDims()[dir / 2] && a.slot(q) != slot) return false;
  }
  const bool inA = slot == SdfGrid::kInsideTile;
  for (int l = 0; l < kBlockVoxels; ++l) {
    const Coord g{b.i * kBlockDim + (l & 7), b.j * kBlockDim + ((l >> 3) & 7), b.k * kBlockDim + (l >> 6)};
    m.cls[n][size_t(l)] = sideClass(inA, fb[l], region, g);
    sol.code[n][size_t(l)] = kNever;
  }
  return true;
}

// Classifies the samples of the solved blocks, and seeds those next to S_A with the time the front needs
// to get there (as codes against base 1, i.e. b = 0: every time is at least 0).
void classify(const SdfGrid& a, const TargetField& target, const SdfGrid* region, Marching& m, ArrivalSolution& sol) {
  const size_t nb = sol.blocks.size();
  const double h = a.voxelSize();
  double fastGrows = 0, fastShrinks = 0;
#pragma omp parallel for schedule(dynamic, 64) reduction(max : fastGrows, fastShrinks)
  for (int64_t n = 0; n < int64_t(nb); ++n) {
    const Coord b = a.blockCoord(sol.blocks[size_t(n)]);
    float scratch[kBlockVoxels];
    const float* fbBlock = target.block(sol.blocks[size_t(n)], scratch);
    if (classifyInsideATile(a, fbBlock, region, m, sol, size_t(n), b)) {
      scaleBlock(fbBlock, m.cls[size_t(n)].data(), h, sol, size_t(n), fastGrows, fastShrinks);
      continue;
    }
    float p[kPadded<1> * kPadded<1> * kPadded<1>];
    gatherHalo<1>(
        a, b, [&](int32_t t) { return a.leaf(t).v; }, a.background(), -a.background(), p, Edge::Clamp);
    double seed[kBlockVoxels];  // U of the seeds, 0 elsewhere
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x) {
          const int c = padIndex<1>(x, y, z), l = localIndex(x, y, z);
          const float fa = p[c], fb = fbBlock[l];
          const bool inA = fa < 0;
          const Coord g{b.i * kBlockDim + x, b.j * kBlockDim + y, b.k * kBlockDim + z};
          const SampleClass k = sideClass(inA, fb, region, g);
          m.cls[size_t(n)][size_t(l)] = k;
          seed[l] = 0;
          if (k != kGrows && k != kShrinks) continue;
          constexpr int sy = kPadded<1>, sz = kPadded<1> * kPadded<1>;
          const bool nextToSA = (p[c - 1] < 0) != inA || (p[c + 1] < 0) != inA || (p[c - sy] < 0) != inA ||
                                (p[c + sy] < 0) != inA || (p[c - sz] < 0) != inA || (p[c + sz] < 0) != inA;
          // Front at S_A, a distance |fa| away, moving at a speed that grows linearly with the distance
          // to S_B: it needs ln(1 + |fa| / |fb|) to get here, so U = 1 / (1 + |fa| / |fb|).
          if (nextToSA) seed[l] = 1 / (1 + std::fabs(double(fa)) / std::fabs(double(fb)));
        }
    scaleBlock(fbBlock, m.cls[size_t(n)].data(), h, sol, size_t(n), fastGrows, fastShrinks);
    BlockScale& s = sol.scale[size_t(n)];
    for (int l = 0; l < kBlockVoxels; ++l) {
      sol.code[size_t(n)][size_t(l)] = seed[l] > 0 ? encode(seed[l], 1.0, s.delta) : kNever;
      if (seed[l] > 0) s.base[m.cls[size_t(n)][size_t(l)] == kGrows ? 0 : 1] = 1.0f;
    }
  }
  m.fastest[0] = fastGrows;
  m.fastest[1] = fastShrinks;
}

// Whether any sample is frozen (only a region, or a sample exactly on S_B, makes one).
bool anyFrozen(const Marching& m) {
  for (const auto& block : m.cls)
    for (uint8_t k : block)
      if (k == kFrozen) return true;
  return false;
}

// Marks fixed samples with a frozen 6-neighbour as pinned (see SampleClass). Outside the solved blocks
// A and B agree, so no neighbour there is frozen. The marks go to a bit per sample first, so that the
// test reads classes that are not being rewritten.
void pinNextToFrozen(const SdfGrid& a, const ArrivalSolution& sol, Marching& m) {
  const size_t nb = sol.blocks.size();
  std::vector<std::array<uint64_t, kBlockVoxels / 64>> pin(nb);
  const Coord dims = a.blockDims();
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < int64_t(nb); ++n) {
    const Coord b = a.blockCoord(sol.blocks[size_t(n)]);
    pin[size_t(n)].fill(0);
    for (int l = 0; l < kBlockVoxels; ++l) {
      if (m.cls[size_t(n)][size_t(l)] != kFixed) continue;
      const int c[3] = {l & 7, (l >> 3) & 7, l >> 6};
      bool frozenNext = false;
      for (int dir = 0; dir < 6 && !frozenNext; ++dir) {
        const int axis = dir / 2, d = dir % 2 ? 1 : -1;
        int q[3] = {c[0], c[1], c[2]};
        q[axis] += d;
        int32_t other = int32_t(n);
        if (q[axis] < 0 || q[axis] >= kBlockDim) {
          Coord nbk = b;
          nbk[axis] += d;
          if (nbk[axis] < 0 || nbk[axis] >= dims[axis]) continue;
          other = sol.index[size_t(a.blockLinear(nbk))];
          if (other < 0) continue;
          q[axis] = (q[axis] + kBlockDim) % kBlockDim;
        }
        frozenNext = m.cls[size_t(other)][size_t(localIndex(q[0], q[1], q[2]))] == kFrozen;
      }
      if (frozenNext) pin[size_t(n)][size_t(l) / 64] |= uint64_t(1) << (l % 64);
    }
  }
  for (size_t n = 0; n < nb; ++n)
    for (int l = 0; l < kBlockVoxels; ++l)
      if (pin[n][size_t(l) / 64] >> (l % 64) & 1) m.cls[n][size_t(l)] = kPinned;
}

// When the whole block is a tile (every value at +bg or at -bg) and its samples on each side of S_B,
// from the closed forms of frameValue: a growing sample sits at +bg until T - ln(1 + bg/F) and at -bg
// from T - ln(1 - bg/F) on (F = |f_B| > bg); a shrinking one the other way round; a fixed one is past
// the band once its relaxation towards f_B has taken it there. The windows are
// shrunk by a margin so rounding can only make a block be computed that then compacts to the tile.
BlockCut cutOf(const SdfGrid& a, const Coord& b, const uint8_t* cls, const double* T, const float* fb,
               const float* atStart, const float* bound, const SdfGrid* region) {
  constexpr double kMargin = 1e-4;
  const float bg = a.background();
  const double past = double(bg) * (1 + 1e-4);  // surely beyond the band after float rounding
  BlockCut c;
  bool canOut = true, canIn = true;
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
    if (cls[s] == kFixed) {
      // f_B + (u - f_B) e^{-t} runs from u to f_B (same side): beyond the band from the start if u is,
      // or once it has relaxed past it if f_B is, at ln((u - f_B) / (-band - f_B)) inside.
      const double u = bound[s], g = fb[s];
      if (u < bg) {
        if (g > past && u >= 0)
          c.outLo = std::max(c.outLo, float(std::log((g - u) / (g - past)) + kMargin));
        else
          canOut = false;
      }
      if (u > -bg) {
        if (g < -past && u <= 0)
          c.inLo = std::max(c.inLo, float(std::log((u - g) / (-past - g)) + kMargin));
        else
          canIn = false;
      }
      continue;
    }
    if (cls[s] == kPinned || cls[s] == kFrozen || std::isinf(T[s])) {
      canOut &= atStart[s] >= bg;  // these keep their value at t = 0 in every frame
      canIn &= atStart[s] <= -bg;
      continue;
    }
    const float before = float(T[s] - std::log1p(bg / f) - kMargin);
    const float after = f > bg ? float(T[s] - std::log1p(-bg / f) + kMargin) : kInf;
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

// Per block: its tile windows (sol.cut), and its part of the end and finish times and of the stuck samples.
void cutBlocks(const SdfGrid& a, const TargetField& target, double tolerance, double finish, ArrivalSolution& sol) {
  const int64_t nb = int64_t(sol.blocks.size());
  sol.cut.resize(size_t(nb));
  const float bg = a.background();
  const FrameTime atStart(0.0);
  double endTime = 0, finishTime = 0, stuckDepth = 0;
  size_t stuck = 0;
#pragma omp parallel for schedule(dynamic, 64) reduction(max : endTime, finishTime, stuckDepth) reduction(+ : stuck)
  for (int64_t n = 0; n < nb; ++n) {
    const Coord bc = a.blockCoord(sol.blocks[size_t(n)]);
    const int32_t slot = a.slot(bc);
    float scratch[kBlockVoxels], start[kBlockVoxels], bound[kBlockVoxels];
    const float* fb = target.block(sol.blocks[size_t(n)], scratch);
    const uint16_t* code = sol.code[size_t(n)].data();
    const BlockScale& s = sol.scale[size_t(n)];
    uint8_t k[kBlockVoxels];
    double T[kBlockVoxels];
    for (int q = 0; q < kBlockVoxels; ++q) {
      const float vA = sampleOf(a, slot, q);
      k[q] = classOf(code[q], vA < 0, fb[q] < 0);
      T[q] = k[q] == kGrows || k[q] == kShrinks ? arrivalTime(code[q], vA < 0, s) : kInf;
      bound[q] = boundOf(vA, fb[q]);
      start[q] = frameValue(code[q], vA, fb[q], atStart.ahead(s.base[0]), atStart.ahead(s.base[1]), s.delta, 1.0f, bg);
      if (k[q] == kGrows || k[q] == kShrinks) {
        const double dist = std::fabs(double(fb[q]));
        // Beyond the sample the front approaches S_B exponentially (speed = distance, d delta/dt = -delta),
        // so it reaches distance `tolerance` at T + ln(|f_B| / tolerance), and `finish` at T + ln(|f_B| / finish).
        if (std::isinf(T[q])) {
          if (dist < tolerance) continue;
          ++stuck;
          stuckDepth = std::max(stuckDepth, dist / a.voxelSize());
          continue;
        }
        if (dist >= tolerance) endTime = std::max(endTime, T[q] + std::log(dist / tolerance));
        if (dist >= finish) finishTime = std::max(finishTime, T[q] + std::log(dist / finish));
      }
    }
    sol.cut[size_t(n)] = cutOf(a, bc, k, T, fb, start, bound, sol.region);
  }
  sol.endTime = endTime;
  sol.finishTime = std::max(endTime, finishTime);
  sol.stuck = stuck;
  sol.stuckDepth = stuckDepth;
}

}  // namespace

ArrivalSolution solveArrival(const SdfGrid& a, TargetField& target, const SdfGrid* region, double tolerance,
                             double finish) {
  ArrivalSolution sol;
  sol.region = region;
  // Only blocks where A and B can differ (a leaf of either, or tiles of different sign) ever change: elsewhere
  // both are tiles of one sign (|f_B| and |phi_A| at least the band), so every frame is that tile.
  sol.blocks = differingBlocks(a, target.grid());
  target.releaseBand();  // from here on only f_B itself is read
  // Small lattices cache f_B of the solved blocks even where it is analytic: every frame reads it again,
  // and below this size the cache costs less than recomputing it (N = 400: 80 MB). Above it, memory
  // rules (N = 2000 would need 6 GB).
  constexpr size_t kCacheBytes = size_t(256) << 20;
  if (sol.blocks.size() * sizeof(Block) <= kCacheBytes)
    target.ensure(sol.blocks);
  else
    target.prepare(sol.blocks);
  sol.index.assign(a.blockCount(), -1);
  for (size_t n = 0; n < sol.blocks.size(); ++n) sol.index[size_t(sol.blocks[n])] = int32_t(n);
  const size_t nb = sol.blocks.size();
  sol.code.resize(nb);
  sol.scale.resize(nb);
  {
    Marching m;
    m.cls.resize(nb);
    classify(a, target, region, m, sol);
    if (anyFrozen(m)) pinNextToFrozen(a, sol, m);
    // Fast marching in order of arrival, in U = e^{-T}. The growing and the shrinking samples never meet
    // (the front does not cross S_B), so the two classes march independently, in parallel. Each march is
    // sequential and pops in a fixed order, so the result does not depend on the thread count.
    const FlatLattice flat(a, sol, target);
    const uint8_t classes[2] = {kGrows, kShrinks};
#pragma omp parallel for schedule(dynamic, 1)
    for (int c = 0; c < 2; ++c) march(flat, m, sol, classes[c]);
    // The class bytes go with the march: pinned and frozen samples carry it in their code.
    size_t changing = 0, unreachable = 0;  // integer sums: the same for any thread count
#pragma omp parallel for schedule(static) reduction(+ : changing, unreachable)
    for (int64_t n = 0; n < int64_t(nb); ++n)
      for (int l = 0; l < kBlockVoxels; ++l) {
        const uint8_t k = m.cls[size_t(n)][size_t(l)] & uint8_t(~kAccepted);
        uint16_t& c = sol.code[size_t(n)][size_t(l)];
        if (k == kGrows || k == kShrinks) {
          ++changing;
          unreachable += c == kNever;
        }
        if (k == kPinned) c = kPinnedCode;
        if (k == kFrozen) c = kFrozenCode;
      }
    sol.changing = changing;
    sol.unreachable = unreachable;
  }
  cutBlocks(a, target, tolerance, finish, sol);
  return sol;
}

}  // namespace lm::detail
