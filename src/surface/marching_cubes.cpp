// Marching cubes on the blocked SdfGrid. See marching_cubes.h for the contract and mc_table.h for how the
// case table is derived.
//
// Work units. A cell can only be cut if a corner lies in a leaf (tiles hold +-background, beyond |iso|),
// or if its corners are tiles of both signs. The latter does not happen in a proper narrow band, but it
// does where an Inside tile touches the domain boundary (outside the domain reads +background) or an
// Outside tile; to stay watertight on any grid such "exposed" Inside tiles are work units too. A unit is
// thus a leaf block or an exposed Inside tile; units are ordered by block linear index.
//
// Cell q (lowest corner q, corners q .. q+1) belongs to the unit with the smallest block linear index
// among the blocks holding its corners: the block of q itself when that is a unit, otherwise one of the
// blocks on q's +1 side. Each unit therefore visits the cells with lowest corner at local coordinates
// -1 .. 7 on every axis and keeps those it owns; every cell that can be cut is visited exactly once.
//
// Vertices. One vertex per crossed lattice edge. An edge is owned by the unit that owns the first of the
// four cells around it (fixed order) that has an owner; that unit creates the vertex, and every other
// unit using the edge refers to it by (owner, global edge id).
//
// Passes (each parallel over units; nothing depends on the thread count, so the output is byte-identical
// for any number of threads):
//  1. count each unit's owned vertices and triangles: triangles from the case table per owned cut cell,
//     vertices from the inside masks (crossed edges the unit owns), so no triangle edge is visited; a
//     prefix sum in unit order gives every unit its range of vertex and triangle ids;
//  2. run the cell loop again, writing vertices and triangles straight into the output (owned
//     vertices numbered in emission order); references to other units' vertices are written as negative
//     codes and listed per unit, and each unit lists the edge ids of its owned vertices that others may
//     refer to (sorted);
//  3. replace the negative codes, looking each reference up by binary search in its owner's list.
// Counting first costs less than buffering the output and copying it (the output memory is touched once,
// and the only intermediate data are the cross-unit references). A count that pass 2 does not reproduce
// is reported as an internal error, never written.
#include "levelmorph/marching_cubes.h"

#include <omp.h>
#if defined(__SSE2__)
#include <immintrin.h>
#endif
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "levelmorph/error.h"
#include "mc_table.h"

namespace lm {

namespace {

// Fewer units than this are processed on the calling thread: a parallel region costs a wake-up and, on a
// busy machine, a wait for every thread to be scheduled, more than a few milliseconds of work.
constexpr int32_t kParallelUnits = 256;

constexpr int kN = kBlockDim + 2;  // samples per axis of a block's neighbourhood: local -1 .. 8
constexpr int kSy = kN, kSz = kN * kN;
constexpr int kSamples = kN * kN * kN;
constexpr int sampleIndex(int x, int y, int z) { return ((z + 1) * kN + (y + 1)) * kN + (x + 1); }
constexpr int kAxisStride[3] = {1, kSy, kSz};
constexpr int cornerOffset(int c) { return (c & 1) + ((c >> 1) & 1) * kSy + ((c >> 2) & 1) * kSz; }
constexpr int kCornerOffset[8] = {cornerOffset(0), cornerOffset(1), cornerOffset(2), cornerOffset(3),
                                  cornerOffset(4), cornerOffset(5), cornerOffset(6), cornerOffset(7)};

// Per cell edge: its key (sample * 3 + axis) relative to the cell's lowest corner's sample * 3.
constexpr int edgeKey(int e) { return kCornerOffset[mc::edgeCorner0(e)] * 3 + mc::edgeAxis(e); }
constexpr int kEdgeKey[12] = {edgeKey(0), edgeKey(1), edgeKey(2), edgeKey(3), edgeKey(4),  edgeKey(5),
                              edgeKey(6), edgeKey(7), edgeKey(8), edgeKey(9), edgeKey(10), edgeKey(11)};

// Inside masks of a unit's neighbourhood, one per row of samples: at(y, z) for local y, z = -1 .. 8.
struct Rows {
  uint16_t m[kN * kN];
  unsigned at(int y, int z) const { return m[(z + 1) * kN + (y + 1)]; }
};

// Units of the 27 blocks around a unit (-1: not a unit, or outside the domain): ownership is then decided
// in local coordinates, without the grid's bounds checks and block index arithmetic.
struct Around {
  int32_t unit[27];
  int32_t at(int dx, int dy, int dz) const { return unit[(dz + 1) * 9 + (dy + 1) * 3 + dx + 1]; }
};

// Set bits of a 10-bit mask (without -mpopcnt, __builtin_popcount is a library call).
struct BitCounts {
  uint8_t n[1024];
  constexpr BitCounts() : n() {
    for (int m = 1; m < 1024; ++m) n[m] = uint8_t(n[m >> 1] + (m & 1));
  }
};
constexpr BitCounts kBitCounts;

// Cross-unit data of the units processed by one thread, appended unit after unit.
struct Arena {
  std::vector<std::pair<int64_t, int32_t>> keys;  // (global edge id, global vertex id), sorted per unit
  std::vector<std::pair<int32_t, int64_t>> refs;  // (owner unit, global edge id)
};

struct UnitOut {
  int32_t arena = -1;
  int64_t nv = 0, nt = 0;                 // owned vertices and triangles (pass 1)
  size_t k0 = 0, nk = 0, r0 = 0, nr = 0;  // key and reference ranges in the arena (pass 2)
};

struct Scratch {
  float val[kSamples];
  int32_t code[kSamples * 3];  // per local edge (sample * 3 + axis): vertex code, valid if stamp matches
  uint32_t stamp[kSamples * 3];
  uint32_t generation = 0;
  Scratch() { std::memset(stamp, 0, sizeof stamp); }
};

class Extractor {
 public:
  Extractor(const SdfGrid& g, float iso) : g_(g), iso_(iso), table_(mc::Table::get()) {
    std::fill(std::begin(insideTile_.v), std::end(insideTile_.v), -g.background());
    std::fill(std::begin(outsideTile_.v), std::end(outsideTile_.v), g.background());
    dims_ = g.voxelDims();
    bdims_ = g.blockDims();
    ext_[0] = int64_t(dims_.i) + 2, ext_[1] = int64_t(dims_.j) + 2, ext_[2] = int64_t(dims_.k) + 2;
    findUnits();
  }

  // Fills `mesh`, reusing its storage (only its capacity matters).
  void run(TriMesh& mesh) {
    const int32_t units = int32_t(units_.size());
    std::vector<UnitOut> outs(static_cast<size_t>(units));

    // Pass 1: count.
#pragma omp parallel if (units >= kParallelUnits)
    {
      Scratch* s = new Scratch;  // ~30 KB per thread
#pragma omp for schedule(dynamic, 8)
      for (int32_t u = 0; u < units; ++u) countUnit(u, *s, outs[size_t(u)]);
      delete s;
    }
    std::vector<int64_t> vbase(size_t(units) + 1, 0), tbase(size_t(units) + 1, 0);
    for (int32_t u = 0; u < units; ++u) {
      vbase[size_t(u) + 1] = vbase[size_t(u)] + outs[size_t(u)].nv;
      tbase[size_t(u) + 1] = tbase[size_t(u)] + outs[size_t(u)].nt;
    }
    if (vbase.back() > std::numeric_limits<int32_t>::max())
      throw Error("surface extraction", "the mesh would have more than 2^31 vertices; use a coarser grid");
    mesh.vertices.clear();
    mesh.triangles.clear();
    if (mesh.vertices.capacity() < size_t(vbase.back())) {
      mesh.vertices.reserve(size_t(vbase.back()));
      adviseHugePages(mesh.vertices.data(), mesh.vertices.capacity() * sizeof(Vec3));
    }
    if (mesh.triangles.capacity() < size_t(tbase.back())) {
      mesh.triangles.reserve(size_t(tbase.back()));
      adviseHugePages(mesh.triangles.data(), mesh.triangles.capacity() * sizeof(mesh.triangles[0]));
    }
    mesh.vertices.resize(size_t(vbase.back()));
    mesh.triangles.resize(size_t(tbase.back()));

    std::vector<Arena> arenas(static_cast<size_t>(omp_get_max_threads()));
    std::atomic<bool> broken{false}, outOfMemory{false};
#pragma omp parallel if (units >= kParallelUnits)
    {
      const int tid = omp_get_thread_num();
      Scratch* s = new Scratch;
      Arena& arena = arenas[size_t(tid)];
      // Pass 2: write vertices and triangles, list keys and references.
#pragma omp for schedule(dynamic, 8)
      for (int32_t u = 0; u < units; ++u) {
        UnitOut& o = outs[size_t(u)];
        const int64_t nv = o.nv, nt = o.nt;
        o.arena = tid;
        if (nt == 0) continue;  // no cut cell (most leaves away from the surface)
        try {
          emitUnit(u, *s, o, arena, mesh.vertices.data() + vbase[size_t(u)], mesh.triangles.data() + tbase[size_t(u)],
                   vbase[size_t(u)]);
        } catch (const std::bad_alloc&) {
          outOfMemory = true;
        }
        if (o.nv != nv || o.nt != nt) broken = true;
      }
      // Pass 3: resolve references (outs and arenas are read-only from here on).
      std::vector<int32_t> resolved;
#pragma omp for schedule(dynamic, 16)
      for (int32_t u = 0; u < units; ++u) {
        const UnitOut& o = outs[size_t(u)];
        if (o.nr == 0 || outOfMemory) continue;
        const Arena& a = arenas[size_t(o.arena)];
        try {
          resolved.resize(o.nr);
        } catch (const std::bad_alloc&) {
          outOfMemory = true;
          continue;
        }
        for (size_t r = 0; r < o.nr; ++r) {
          const auto [owner, edge] = a.refs[o.r0 + r];
          const UnitOut& w = outs[size_t(owner)];
          const auto* first = arenas[size_t(w.arena)].keys.data() + w.k0;
          const auto* last = first + w.nk;
          const auto* it = std::lower_bound(first, last, std::pair<int64_t, int32_t>{edge, INT32_MIN});
          if (it == last || it->first != edge) {
            broken = true;
            resolved[r] = 0;
          } else {
            resolved[r] = it->second;
          }
        }
        auto* tri = mesh.triangles.data() + tbase[size_t(u)];
        for (int64_t t = 0; t < o.nt; ++t)
          for (int32_t& v : tri[t])
            if (v < 0) v = resolved[size_t(-v - 1)];
      }
      delete s;
    }
    if (outOfMemory) throw std::bad_alloc();
    if (broken) throw Error("surface extraction", "internal error: inconsistent vertex ownership");
  }

 private:
  bool blockInDomain(int bx, int by, int bz) const {
    return bx >= 0 && by >= 0 && bz >= 0 && bx < bdims_.i && by < bdims_.j && bz < bdims_.k;
  }
  int32_t slotAt(int bx, int by, int bz) const {
    return blockInDomain(bx, by, bz) ? g_.slot(Coord{bx, by, bz}) : SdfGrid::kOutsideTile;
  }
  int32_t unitAt(int bx, int by, int bz) const {
    return blockInDomain(bx, by, bz) ? unitOf_[size_t(g_.blockLinear(Coord{bx, by, bz}))] : -1;
  }

  // Units: all leaves, plus the Inside tiles with an Outside tile or the domain's exterior among their
  // 26 neighbours. unitOf_ maps a block's linear index to its unit (or -1).
  void findUnits() {
    const int64_t nb = int64_t(g_.blockCount());
    std::vector<uint8_t> isUnit(size_t(nb), 0);
#pragma omp parallel for schedule(static, 4096) if (nb > 65536)
    for (int64_t n = 0; n < nb; ++n) {
      const int32_t sl = g_.slotLinear(n);
      if (sl >= 0) {
        isUnit[size_t(n)] = 1;
      } else if (sl == SdfGrid::kInsideTile) {
        const Coord b = g_.blockCoord(n);
        bool exposed = false;
        for (int m = 0; m < 27 && !exposed; ++m)
          exposed = slotAt(b.i + m % 3 - 1, b.j + (m / 3) % 3 - 1, b.k + m / 9 - 1) == SdfGrid::kOutsideTile;
        isUnit[size_t(n)] = exposed;
      }
    }
    unitOf_.assign(size_t(nb), -1);
    for (int64_t n = 0; n < nb; ++n)
      if (isUnit[size_t(n)]) {
        unitOf_[size_t(n)] = int32_t(units_.size());
        units_.push_back(n);
      }
  }

  // out[n] for the 27 blocks around b (n = (dz + 1) * 9 + (dy + 1) * 3 + dx + 1): byLinear(linear index)
  // for a block away from the domain's faces, whose neighbours all exist, else checked(x, y, z).
  template <class ByLinear, class Checked>
  void forNeighbours(const Coord& b, int32_t* out, ByLinear&& byLinear, Checked&& checked) const {
    const bool interior =
        b.i > 0 && b.j > 0 && b.k > 0 && b.i + 1 < bdims_.i && b.j + 1 < bdims_.j && b.k + 1 < bdims_.k;
    if (interior) {
      const int64_t sy = bdims_.i, sz = int64_t(bdims_.i) * bdims_.j, c = g_.blockLinear(b);
      for (int n = 0; n < 27; ++n) out[n] = byLinear(c + (n / 9 - 1) * sz + ((n / 3) % 3 - 1) * sy + (n % 3 - 1));
    } else {
      for (int n = 0; n < 27; ++n) out[n] = checked(b.i + n % 3 - 1, b.j + (n / 3) % 3 - 1, b.k + n / 9 - 1);
    }
  }

  Around around(const Coord& b) const {
    Around ar;
    forNeighbours(
        b, ar.unit, [&](int64_t n) { return unitOf_[size_t(n)]; },
        [&](int x, int y, int z) { return unitAt(x, y, z); });
    return ar;
  }

  // The unit that processes the cell with lowest corner q (local sample coordinates, -2 .. 8), or -1 if
  // none of its corners lies in a unit.
  static int32_t cellOwner(const Around& ar, int qx, int qy, int qz) {
    const int bx = qx >> kBlockLog2, by = qy >> kBlockLog2, bz = qz >> kBlockLog2;  // floor (C++20): -1 .. 1
    constexpr int m7 = kBlockDim - 1;
    const int spill = ((qx & m7) == m7) | (((qy & m7) == m7) << 1) | (((qz & m7) == m7) << 2);
    for (int m = 0; m < 8; ++m) {  // increasing block linear index
      if (m & ~spill) continue;
      const int32_t s = ar.at(bx + (m & 1), by + ((m >> 1) & 1), bz + ((m >> 2) & 1));
      if (s >= 0) return s;
    }
    return -1;
  }

  // The unit that creates the vertex of the edge from local sample p (-1 .. 8) along axis a.
  static int32_t edgeOwner(const Around& ar, int px, int py, int pz, int a) {
    const auto perp = mc::perpAxes(a);
    for (int d = 0; d < 4; ++d) {
      int q[3] = {px, py, pz};
      q[perp[0]] -= d & 1;
      q[perp[1]] -= d >> 1;
      const int32_t s = cellOwner(ar, q[0], q[1], q[2]);
      if (s >= 0) return s;
    }
    return -1;
  }

  int64_t edgeId(int gx, int gy, int gz, int a) const {
    return (((int64_t(gz) + 1) * ext_[1] + (gy + 1)) * ext_[0] + (gx + 1)) * 3 + a;
  }

  // Copies the block's samples and one layer of its neighbours' into s.val. Tiles read from a block of
  // their constant value, so every row is copied the same way, without a branch.
  void gather(const Coord& b, Scratch& s) const {
    int32_t slots[27];
    forNeighbours(
        b, slots, [&](int64_t n) { return g_.slotLinear(n); }, [&](int x, int y, int z) { return slotAt(x, y, z); });
    const float* ptr[27];
    for (int n = 0; n < 27; ++n) {
      const int32_t sl = slots[n];
      ptr[n] = sl >= 0 ? g_.leaf(sl).v : (sl == SdfGrid::kInsideTile ? insideTile_.v : outsideTile_.v);
    }
    for (int z = -1; z <= kBlockDim; ++z) {
      const int nz = z < 0 ? 0 : (z < kBlockDim ? 1 : 2), lz = z & (kBlockDim - 1);
      for (int y = -1; y <= kBlockDim; ++y) {
        const int ny = y < 0 ? 0 : (y < kBlockDim ? 1 : 2), ly = y & (kBlockDim - 1);
        float* row = s.val + sampleIndex(-1, y, z);
        const float* const* p = ptr + nz * 9 + ny * 3;
        // x = -1 from the -x neighbour, 0..7 from the centre column, 8 from the +x neighbour.
        row[0] = p[0][localIndex(kBlockDim - 1, ly, lz)];
        std::memcpy(row + 1, p[1] + localIndex(0, ly, lz), kBlockDim * sizeof(float));
        row[kBlockDim + 1] = p[2][localIndex(0, ly, lz)];
      }
    }
  }

  // Inside bits, one 10-bit mask per row of samples (bit x + 1 for local x = -1 .. 8). SSE compares four
  // samples at a time into a bitmap of the whole neighbourhood, which is then cut into rows: a compare and
  // shift per sample was the extractor's hottest line. NaN compares false (outside) either way.
  static void insideRows(const float* val, float iso, Rows& r) {
    uint64_t bits[(kSamples + 63) / 64 + 1] = {};  // + 1: a row's high bits are read from the next word
#if defined(__SSE2__)
    static_assert(kSamples % 4 == 0);
    const __m128 t = _mm_set1_ps(iso);
    for (int n = 0; n < kSamples; n += 4)  // a group of four never straddles a word
      bits[n >> 6] |= uint64_t(_mm_movemask_ps(_mm_cmplt_ps(_mm_loadu_ps(val + n), t))) << (n & 63);
#else
    for (int n = 0; n < kSamples; ++n) bits[n >> 6] |= uint64_t(val[n] < iso) << (n & 63);
#endif
    for (int row = 0; row < kN * kN; ++row) {
      const int bit = row * kN, w = bit >> 6, sh = bit & 63;
      uint64_t m = bits[w] >> sh;
      if (sh > 64 - kN) m |= bits[w + 1] << (64 - sh);
      r.m[row] = uint16_t(m & 0x3ff);
    }
  }

  // Gathers the unit's neighbourhood and its inside masks; false when no cell in it is cut.
  bool prepare(const Coord& b, Scratch& s, Rows& r) const {
    gather(b, s);
    insideRows(s.val, iso_, r);
    unsigned any = 0, all = 0x3ff;
    for (const uint16_t m : r.m) any |= m, all &= m;
    return any != 0 && all != 0x3ff;
  }

  // Calls f(x, y, z, config) for every cut cell the unit owns (lowest corner at local x, y, z).
  template <class F>
  static void forOwnedCutCells(int32_t unit, const Around& ar, const Rows& r, F&& f) {
    for (int z = -1; z < kBlockDim; ++z)
      for (int y = -1; y < kBlockDim; ++y) {
        const unsigned m00 = r.at(y, z), m10 = r.at(y + 1, z), m01 = r.at(y, z + 1), m11 = r.at(y + 1, z + 1);
        // Cells x = -1 .. 7 (bit x + 1) with corners on both sides.
        const unsigned in4 = m00 & m10 & m01 & m11, out4 = ~(m00 | m10 | m01 | m11);
        unsigned cut = ~((in4 & (in4 >> 1)) | (out4 & (out4 >> 1))) & 0x1ffu;
        while (cut) {
          const int bit = __builtin_ctz(cut);
          cut &= cut - 1;
          const int x = bit - 1;
          if ((x | y | z) < 0 && cellOwner(ar, x, y, z) != unit) continue;
          f(x, y, z,
            int(((m00 >> bit) & 3) | (((m10 >> bit) & 3) << 2) | (((m01 >> bit) & 3) << 4) |
                (((m11 >> bit) & 3) << 6)));
        }
      }
  }

  // The cell's triangulation: ambiguous faces resolved by the asymptotic decider on the face's own
  // samples, read in canonical order, so both cells sharing the face decide alike.
  const mc::Case& cellCase(int config, int si, const Scratch& s) const {
    int faceBits = 0;
    if (const int amb = table_.ambiguousFaces(config)) {
      const double isoD = iso_;
      for (int f = 0; f < 6; ++f) {
        if (!((amb >> f) & 1)) continue;
        const double a00 = double(s.val[si + kCornerOffset[mc::faceCorner(f, 0)]]) - isoD;
        const double a10 = double(s.val[si + kCornerOffset[mc::faceCorner(f, 1)]]) - isoD;
        const double a01 = double(s.val[si + kCornerOffset[mc::faceCorner(f, 2)]]) - isoD;
        const double a11 = double(s.val[si + kCornerOffset[mc::faceCorner(f, 3)]]) - isoD;
        const double num = a00 * a11 - a10 * a01;  // saddle value = num / (a00 + a11 - a10 - a01)
        // The denominator has the sign of a00 (the diagonal 00-11 shares a sign), so the saddle is
        // inside (< 0: the inside corners are connected) iff num has the opposite sign to a00.
        const bool connected = a00 < 0 ? num > 0 : num < 0;
        if (connected) faceBits |= 1 << f;
      }
    }
    return table_.lookup(config, faceBits);
  }

  // Vertices the unit creates: one per crossed edge it owns. Every cell around a crossed edge is cut and
  // uses the edge, so the owner always meets it; the count thus comes from the masks alone. Edges that
  // start inside the block are the unit's own; only those on the neighbourhood's shell (bit 0 or 9, or a
  // row outside 0..7) need edgeOwner.
  static int64_t countOwnedVertices(int32_t unit, const Around& ar, const Rows& r) {
    int64_t n = 0;
    auto shell = [&](unsigned crossed, int y, int z, int a) {  // bit i: the edge from local x = i - 1
      for (; crossed; crossed &= crossed - 1) n += edgeOwner(ar, __builtin_ctz(crossed) - 1, y, z, a) == unit;
    };
    auto inner = [](int y, int z) { return unsigned(y) < unsigned(kBlockDim) && unsigned(z) < unsigned(kBlockDim); };
    auto count = [&](unsigned crossed, unsigned shellBits, int y, int z, int a) {
      if (inner(y, z)) {
        n += kBitCounts.n[crossed & ~shellBits];
        shell(crossed & shellBits, y, z, a);
      } else {
        shell(crossed, y, z, a);
      }
    };
    for (int z = -1; z <= kBlockDim; ++z)
      for (int y = -1; y <= kBlockDim; ++y) {
        const unsigned m = r.at(y, z);
        count((m ^ (m >> 1)) & 0x1ffu, 0x001u, y, z, 0);
        if (y < kBlockDim) count(m ^ r.at(y + 1, z), 0x201u, y, z, 1);
        if (z < kBlockDim) count(m ^ r.at(y, z + 1), 0x201u, y, z, 2);
      }
    return n;
  }

  // Pass 1: the unit's owned vertices and triangles, without visiting any edge of a triangle.
  void countUnit(int32_t unit, Scratch& s, UnitOut& uo) const {
    const Coord b = g_.blockCoord(units_[size_t(unit)]);
    Rows r;
    int64_t nt = 0;
    if (!prepare(b, s, r)) {
      uo.nt = uo.nv = 0;
      return;
    }
    const Around ar = around(b);
    forOwnedCutCells(unit, ar, r, [&](int x, int y, int z, int config) {
      nt += cellCase(config, sampleIndex(x, y, z), s).triangles;
    });
    uo.nt = nt;
    uo.nv = nt > 0 ? countOwnedVertices(unit, ar, r) : 0;  // an edge's owner owns a cut cell around it
  }

  // Pass 2: writes the unit's vertices (ids vertexBase + n) to verts and its triangles to tris; records
  // keys and references in the arena.
  void emitUnit(int32_t unit, Scratch& s, UnitOut& uo, Arena& arena, Vec3* verts, std::array<int32_t, 3>* tris,
                int64_t vertexBase) const {
    const Coord b = g_.blockCoord(units_[size_t(unit)]);
    int64_t nv = 0, nt = 0;
    uo.k0 = arena.keys.size(), uo.r0 = arena.refs.size();
    Rows r;
    if (prepare(b, s, r)) {
      if (++s.generation == 0) {  // wrapped: clear the stamps once every 2^32 units
        std::memset(s.stamp, 0, sizeof s.stamp);
        s.generation = 1;
      }
      const uint32_t gen = s.generation;
      const int ox = b.i * kBlockDim, oy = b.j * kBlockDim, oz = b.k * kBlockDim;
      const double isoD = iso_;
      const Around ar = around(b);
      forOwnedCutCells(unit, ar, r, [&](int x, int y, int z, int config) {
        const int si = sampleIndex(x, y, z);
        const mc::Case& c = cellCase(config, si, s);
        for (int t = 0; t < c.triangles; ++t)
          for (int j = 0; j < 3; ++j) {
            const int e = c.edge[3 * t + j];
            const int key = si * 3 + kEdgeKey[e];
            if (s.stamp[key] != gen) {
              s.stamp[key] = gen;
              const int a = mc::edgeAxis(e), c0 = mc::edgeCorner0(e);
              const int px = x + (c0 & 1), py = y + ((c0 >> 1) & 1), pz = z + ((c0 >> 2) & 1);
              const bool local = unsigned(px) < unsigned(kBlockDim) && unsigned(py) < unsigned(kBlockDim) &&
                                 unsigned(pz) < unsigned(kBlockDim);
              const int gx = ox + px, gy = oy + py, gz = oz + pz;
              int32_t owner = local ? unit : edgeOwner(ar, px, py, pz, a);
              if (owner < 0) owner = unit;  // cannot happen: this very cell is around the edge
              if (owner == unit) {
                // v0 and v1 straddle iso (one < iso <= other), so v1 != v0 and t lies in [0, 1]; a NaN
                // sample (counted as outside) puts the vertex at the edge's midpoint.
                const int s0 = si + kCornerOffset[c0];
                const float v0 = s.val[s0], v1 = s.val[s0 + kAxisStride[a]];
                double f = (isoD - double(v0)) / (double(v1) - double(v0));
                f = f >= 0.0 ? (f <= 1.0 ? f : 1.0) : (f < 0.0 ? 0.0 : 0.5);
                Vec3 idx{double(gx), double(gy), double(gz)};
                idx[a] += f;
                verts[nv] = g_.worldOf(idx);
                const int32_t id = int32_t(vertexBase + nv++);
                s.code[key] = id;
                // Other units can only use this edge if a cell around it is not this unit's own.
                const auto perp = mc::perpAxes(a);
                const int pl[3] = {px, py, pz};
                if (pl[perp[0]] == 0 || pl[perp[1]] == 0 || !local) arena.keys.push_back({edgeId(gx, gy, gz, a), id});
              } else {
                arena.refs.push_back({owner, edgeId(gx, gy, gz, a)});
                s.code[key] = -int32_t(arena.refs.size() - uo.r0);
              }
            }
            tris[nt + t][size_t(j)] = s.code[key];
          }
        nt += c.triangles;
      });
    }
    uo.nv = nv, uo.nt = nt;
    uo.nk = arena.keys.size() - uo.k0, uo.nr = arena.refs.size() - uo.r0;
    std::sort(arena.keys.begin() + ptrdiff_t(uo.k0), arena.keys.end());
  }

  const SdfGrid& g_;
  const float iso_;
  const mc::Table& table_;
  Coord dims_, bdims_;
  int64_t ext_[3];
  std::vector<int64_t> units_;      // block linear index of each unit, ascending
  std::vector<int32_t> unitOf_;     // [blockCount] unit index or -1
  Block insideTile_, outsideTile_;  // what gather reads for tiles (and outside the domain)
};

}  // namespace

void extractSurface(const SdfGrid& grid, TriMesh& out, float iso) {
  if (!std::isfinite(iso) || !(std::fabs(iso) < grid.background()))
    throw Error("iso", "iso value " + std::to_string(iso) + " must lie strictly inside the narrow band (|iso| < " +
                           std::to_string(grid.background()) + ")");
  if (grid.blockCount() == 0) {
    out.vertices.clear();
    out.triangles.clear();
    return;
  }
  Extractor(grid, iso).run(out);
}

TriMesh extractSurface(const SdfGrid& grid, float iso) {
  TriMesh mesh;
  extractSurface(grid, mesh, iso);
  return mesh;
}

}  // namespace lm
