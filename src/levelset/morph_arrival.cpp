// Arrival-time morphing. With F = -f_B static, the front expands inside B and contracts outside it and
// never crosses S_B (F = 0 there), so each sample of A xor B changes side exactly once, at the time T the
// front reaches it: T = 0 on S_A and |grad T| = 1 / |f_B| (the level-set equation with a one-signed
// static speed is equivalent to this Eikonal equation; Osher & Sethian 1988, Sethian 1996). Samples where
// A and B agree never change. Parts of B\A not connected to A through B are never reached (T = inf),
// exactly as the time-stepping front never reaches them.
#include "morph_arrival.h"

#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>

#include "bucket_queue.h"
#include "levelmorph/block_halo.h"
#include "levelmorph/error.h"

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

// A frame time: the fixed samples' relaxation factor e^{-t}, and e^t, from which each block's e^{b - t}
// is taken once (b its base times).
struct FrameTime {
  float decay;
  double growth;
  explicit FrameTime(double t) : decay(float(std::exp(-t))), growth(std::exp(t)) {}
  // e^{b - t} for base u = e^{-b} (0 where the class has no time in the block).
  float ahead(float u) const { return u > 0 ? float(1 / (double(u) * growth)) : 0.0f; }
};

// The value of a sample in the frame, given its code, A's value there, f_B, and its block's e^{b - t}
// per class (ahead) and code step. Branch-free, so that the loop over a block's samples vectorises.
[[gnu::always_inline]] inline float frameValue(uint16_t c, float vA, float fb, float ahead0, float ahead1, float delta,
                                               float decay, float bg) {
  const bool inA = vA < 0, inB = fb < 0;
  // Fixed: the frame starts from the bound u (boundOf). Between such a sample and S_B the frame's surface
  // may run through a sliver of A xor B thinner than a voxel, with no sample to carry an arrival time;
  // by the same exponential law its gap to S_B shrinks as e^{-t}, so the distance is
  // f_B + (u - f_B) e^{-t}: u at t = 0, f_B (the target's own value) as the morph converges.
  const float u = boundOf(vA, fb);
  const float relaxed = std::clamp(fb + (u - fb) * decay, std::min(u, fb), std::max(u, fb));  // no rounding past them
  // Changing: with speed equal to the distance to S_B the front's gap to S_B along the normal decays as
  // e^{-t}, so a sample at |f_B| from S_B reached at time T is (e^{T-t} - 1) |f_B| from the front at time
  // t (exact for a planar S_B; (T - t) |f_B| to first order near the front). e^{T - t} is the block's
  // e^{b - t} over the code's 1 - c delta (see CodeBlock).
  // One select per statement: nested conditionals keep the compiler from turning them into vector selects.
  const float ahead = inA ? ahead1 : ahead0;
  const float gap = (ahead / (1.0f - float(c) * delta) - 1.0f) * std::fabs(fb);
  const float front = inB ? gap : -gap;
  const float fixedValue = c == kPinnedCode ? u : relaxed;
  const bool changes = inA != inB;
  float v = changes ? front : fixedValue;
  v = v < -bg ? -bg : v;
  v = v > bg ? bg : v;
  // Frozen samples, and changing ones the front never reaches, keep A's value.
  const bool keepsA = changes & (c >= kFrozenCode);
  return keepsA ? vA : v;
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
  float scratch[kBlockVoxels];
  const float* fb = target.block(l, scratch);
  const uint16_t* c = sol.code[n].data();
  const BlockScale& s = sol.scale[n];
  const float ahead0 = ft.ahead(s.base[0]), ahead1 = ft.ahead(s.base[1]), delta = s.delta, decay = ft.decay;
#pragma omp simd
  for (int q = 0; q < kBlockVoxels; ++q) v[q] = frameValue(c[q], vA[q], fb[q], ahead0, ahead1, delta, decay, bg);
  int64_t count = 0;
  double sum = 0;  // the order of this sum is fixed by the code, not by the thread count
  if (!sol.region) {
    // The count vectorises; the sum of |f_B| stays in sample order, so that M does not depend on the
    // vector width either, and is skipped where nothing differs (most blocks).
    int32_t n32 = 0;
#pragma omp simd reduction(+ : n32)
    for (int q = 0; q < kBlockVoxels; ++q) n32 += int32_t(v[q] < 0) ^ int32_t(fb[q] < 0);
    count = n32;
    for (int q = 0; q < kBlockVoxels && n32 > 0; ++q)
      if ((v[q] < 0) != (fb[q] < 0)) sum += std::fabs(double(fb[q]));
  } else {
    const Coord bc = a.blockCoord(l);
    for (int q = 0; q < kBlockVoxels; ++q) {
      const bool d = (v[q] < 0) != (fb[q] < 0) && inRegion(sol.region, bc, q);
      count += d;
      sum += d ? std::fabs(double(fb[q])) : 0.0;
    }
  }
  differ = count;
  weighted = sum;
}

// Per block: its tile windows (sol.cut), and its part of the end time and of the stuck samples.
void cutBlocks(const SdfGrid& a, const TargetField& target, double tolerance, ArrivalSolution& sol) {
  const int64_t nb = int64_t(sol.blocks.size());
  sol.cut.resize(size_t(nb));
  const float bg = a.background();
  const FrameTime atStart(0.0);
  double endTime = 0;
  size_t stuck = 0;
#pragma omp parallel for schedule(dynamic, 64) reduction(max : endTime) reduction(+ : stuck)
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
        // so it reaches distance `tolerance` at T + ln(|f_B| / tolerance).
        if (dist < tolerance) continue;
        if (std::isinf(T[q]))
          ++stuck;
        else
          endTime = std::max(endTime, T[q] + std::log(dist / tolerance));
      }
    }
    sol.cut[size_t(n)] = cutOf(a, bc, k, T, fb, start, bound, sol.region);
  }
  sol.endTime = endTime;
  sol.stuck = stuck;
}

}  // namespace

ArrivalSolution solveArrival(const SdfGrid& a, TargetField& target, const SdfGrid* region, double tolerance) {
  ArrivalSolution sol;
  sol.region = region;
  sol.blocks = changingBlocks(a, target.grid());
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
  cutBlocks(a, target, tolerance, sol);
  return sol;
}

SdfGrid arrivalFrame(const SdfGrid& a, const TargetField& target, const ArrivalSolution& sol, double t,
                     FrameCounts* counts) {
  if (!sol.frameTimes.empty() &&
      std::find(sol.frameTimes.begin() + long(sol.firstFrame), sol.frameTimes.end(), t) == sol.frameTimes.end())
    throw Error("morph", "internal: a frame at a time other than those its codes were kept for");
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
  releaseUnusedCapacity(values);  // the candidates that came out as tiles
  f.adoptLeaves(std::move(leaves), std::move(values));
  return f;
}

// Gives back the pages of an array of `count` items of `size` bytes that hold only items settled(i) says
// no later frame reads, one madvise per run of such pages; a page given back again costs nothing.
template <class Settled>
void releasePages(const void* data, size_t count, size_t size, const Settled& settled) {
#if defined(__linux__) && defined(MADV_DONTNEED)
  constexpr uintptr_t kPage = 4096;
  const uintptr_t base = uintptr_t(data), end = base + count * size;
  auto free = [&](uintptr_t page) {
    for (size_t i = (page - base) / size; i <= (page + kPage - 1 - base) / size; ++i)
      if (!settled(i)) return false;
    return true;
  };
  for (uintptr_t page = (base + kPage - 1) & ~(kPage - 1); page + kPage <= end;) {
    if (!free(page)) {
      page += kPage;
      continue;
    }
    uintptr_t to = page + kPage;
    while (to + kPage <= end && free(to)) to += kPage;
    (void)madvise(reinterpret_cast<void*>(page), to - page, MADV_DONTNEED);
    page = to;
  }
#else
  (void)data, (void)count, (void)size, (void)settled;
#endif
}

void releaseSettledCodes(ArrivalSolution& sol, const std::vector<double>& times, size_t from) {
  const size_t nb = sol.blocks.size();
  if (sol.frameTimes != times) {  // the last of these times at which each block is not a whole tile
    sol.frameTimes = times;
    sol.lastLeaf.assign(nb, -1);
#pragma omp parallel for schedule(static)
    for (int64_t n = 0; n < int64_t(nb); ++n) {
      const BlockCut& c = sol.cut[size_t(n)];
      for (size_t k = times.size(); k-- > 0;) {
        const double t = times[k];
        if (!((c.outLo <= t && t <= c.outHi) || (c.inLo <= t && t <= c.inHi))) {
          sol.lastLeaf[size_t(n)] = int32_t(k);
          break;
        }
      }
    }
  }
  sol.firstFrame = from;
  releasePages(sol.code.data(), nb, sizeof(CodeBlock), [&](size_t n) { return sol.lastLeaf[n] < int32_t(from); });
}

void releaseSettledLeaves(const ArrivalSolution& sol, SdfGrid& a) {
  if (a.leafCount() == 0) return;
  releasePages(&a.leaf(0), a.leafCount(), sizeof(Block), [&](size_t s) {
    const int32_t n = sol.index[size_t(a.leafLinear(int32_t(s)))];
    return n >= 0 && sol.lastLeaf[size_t(n)] < int32_t(sol.firstFrame);
  });
}

std::vector<double> arrivalTimesAtRanks(const SdfGrid& a, const ArrivalSolution& sol, double tEnd,
                                        const std::function<std::vector<size_t>(size_t count)>& ranksFor) {
  constexpr int kBins = 1 << 16;
  const double binsPerTime = tEnd > 0 ? kBins / tEnd : 0;
  // Calls fn(time) for every reached sample with T <= tEnd, block by block (in parallel).
  auto forEachTime = [&](auto&& fn) {
#pragma omp parallel for schedule(dynamic, 64)
    for (int64_t n = 0; n < int64_t(sol.blocks.size()); ++n) {
      const int32_t slot = a.slotLinear(sol.blocks[size_t(n)]);
      for (int q = 0; q < kBlockVoxels; ++q) {
        const uint16_t c = sol.code[size_t(n)][size_t(q)];
        if (c > kMaxCode) continue;  // only reached changing samples hold a time
        const double T = arrivalTime(c, sampleOf(a, slot, q) < 0, sol.scale[size_t(n)]);
        if (T <= tEnd) fn(T);
      }
    }
  };
  auto binOf = [&](double T) { return std::min(kBins - 1, int(std::max(0.0, T) * binsPerTime)); };
  std::vector<std::atomic<int64_t>> hist(kBins);
  forEachTime([&](double T) { hist[size_t(binOf(T))].fetch_add(1, std::memory_order_relaxed); });
  std::vector<int64_t> below(kBins + 1, 0);  // samples in the bins before each
  for (int b = 0; b < kBins; ++b) below[size_t(b) + 1] = below[size_t(b)] + hist[size_t(b)].load();
  const std::vector<size_t> ranks = ranksFor(size_t(below.back()));
  // The bins that hold the ranks, and their times, sorted (the order of collection does not matter).
  std::vector<int> binOfRank(ranks.size());
  std::vector<uint8_t> wanted(kBins, 0);
  for (size_t r = 0; r < ranks.size(); ++r) {
    if (ranks[r] < 1 || ranks[r] > size_t(below.back())) continue;
    binOfRank[r] = int(std::upper_bound(below.begin(), below.end(), int64_t(ranks[r]) - 1) - below.begin()) - 1;
    wanted[size_t(binOfRank[r])] = 1;
  }
  std::vector<std::vector<double>> values(kBins);
  std::mutex lock;
  forEachTime([&](double T) {
    const int b = binOf(T);
    if (!wanted[size_t(b)]) return;
    std::lock_guard<std::mutex> guard(lock);
    values[size_t(b)].push_back(T);
  });
  std::vector<double> out(ranks.size(), tEnd);
  for (size_t r = 0; r < ranks.size(); ++r) {
    if (ranks[r] < 1 || ranks[r] > size_t(below.back())) continue;
    std::vector<double>& v = values[size_t(binOfRank[r])];
    std::sort(v.begin(), v.end());
    out[r] = v[ranks[r] - 1 - size_t(below[size_t(binOfRank[r])])];
  }
  return out;
}

}  // namespace lm::detail
