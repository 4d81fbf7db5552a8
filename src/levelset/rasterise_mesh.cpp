// Mesh to narrow-band SDF: exact distance to the triangles in the band, robust sign.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "levelmorph/error.h"
#include "levelmorph/rasterise.h"
#include "mesh_prep.h"
#include "triangle_distance.h"
#include "winding.h"

namespace lm {

namespace {

using detail::ScanlineWinding;

// Parallel regions cost a wake-up (and, on a busy machine, a wait for every thread to be scheduled);
// loops over fewer triangles than this run on the calling thread.
constexpr size_t kParallelTriangles = 4096;

struct TriData {
  Vec3 a, b, c, n;  // index space; n unit normal
  Coord lo, hi;     // sample range within `band` of the triangle (clamped to the domain)
  // The triangle's prism (well-shaped triangles only, where n is accurate): plane(p) = n.p - planeOff,
  // side_e(p) = m[e].p - sideOff[e] (m[e]: unit in-plane normal of edge e pointing away from the
  // triangle; edge e runs from corner e to corner e + 1, vector edge[e], invLen2[e] = 1 / |edge[e]|^2).
  // Since m[e] is perpendicular to n, dist^2 >= plane^2 + max(0, side_0, side_1, side_2)^2; where all
  // sides are <= 0 the point projects into the triangle and dist^2 = plane^2, otherwise the nearest point
  // lies on an edge whose side is positive.
  bool prism = false;
  Vec3 m[3], edge[3];
  double planeOff = 0, sideOff[3] = {}, invLen2[3] = {};
  Vec3 inv[5];  // componentwise reciprocals of n, -n, m[0], m[1], m[2] (used where nonzero)
  Vec3 centre;  // bounding ball (centroid, radius to the farthest corner): dist >= |p - centre| - radius
  double radius = 0;
};

std::vector<TriData> triangleData(const TriMesh& m, const SdfGrid& g, double band) {
  std::vector<TriData> out;
  out.reserve(m.triangles.size());
  adviseHugePages(out.data(), m.triangles.size() * sizeof(TriData));
  out.resize(m.triangles.size());
  const Coord d = g.voxelDims();
#pragma omp parallel for schedule(static) if (m.triangles.size() >= kParallelTriangles)
  for (int64_t t = 0; t < int64_t(m.triangles.size()); ++t) {
    const auto& tri = m.triangles[size_t(t)];
    TriData& td = out[size_t(t)];
    td.a = m.vertices[size_t(tri[0])];
    td.b = m.vertices[size_t(tri[1])];
    td.c = m.vertices[size_t(tri[2])];
    const Vec3 cr = cross(td.b - td.a, td.c - td.a);
    td.n = normalize(cr);
    Vec3 lo = vmin(vmin(td.a, td.b), td.c), hi = vmax(vmax(td.a, td.b), td.c);
    for (int ax = 0; ax < 3; ++ax) {
      td.lo[ax] = int32_t(std::clamp(std::ceil(lo[ax] - band), 0.0, double(d[ax] - 1)));
      td.hi[ax] = int32_t(std::clamp(std::floor(hi[ax] + band), -1.0, double(d[ax] - 1)));
    }
    // sin(angle at a) >= 1e-3: the normal (and so the prism) is accurate to ~1e-13; slivers below that
    // take the plain point-triangle distance.
    td.prism = length(cr) >= 1e-3 * length(td.b - td.a) * length(td.c - td.a);
    if (td.prism) {
      const Vec3 v[3] = {td.a, td.b, td.c};
      td.planeOff = dot(td.n, td.a);
      for (int e = 0; e < 3; ++e) {
        td.edge[e] = v[(e + 1) % 3] - v[e];
        td.invLen2[e] = 1.0 / length2(td.edge[e]);
        td.m[e] = normalize(cross(td.edge[e], td.n));
        td.sideOff[e] = dot(td.m[e], v[e]);
      }
      const Vec3 A[5] = {td.n, -td.n, td.m[0], td.m[1], td.m[2]};
      for (int k = 0; k < 5; ++k)
        for (int ax = 0; ax < 3; ++ax) td.inv[k][ax] = A[k][ax] != 0 ? 1.0 / A[k][ax] : 0.0;
      td.centre = (td.a + td.b + td.c) / 3.0;
      td.radius =
          std::sqrt(std::max({length2(td.a - td.centre), length2(td.b - td.centre), length2(td.c - td.centre)}));
    }
  }
  return out;
}

// (block, triangle) pairs for every block that may hold samples within `band` of the triangle, sorted by
// block, then triangle; packed as block << 32 | triangle.
using BinKey = uint64_t;
inline int64_t keyBlock(BinKey k) { return int64_t(k >> 32); }
inline int32_t keyTriangle(BinKey k) { return int32_t(uint32_t(k)); }

std::vector<BinKey> binTriangles(const std::vector<TriData>& tris, const SdfGrid& g, double band) {
  const int nthreads = omp_get_max_threads();
  std::vector<std::vector<BinKey>> local(static_cast<size_t>(nthreads));
  const double half = 0.5 * (kBlockDim - 1);
#pragma omp parallel if (tris.size() >= kParallelTriangles)
  {
    auto& out = local[size_t(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (int64_t t = 0; t < int64_t(tris.size()); ++t) {
      const TriData& td = tris[size_t(t)];
      if (td.lo.i > td.hi.i || td.lo.j > td.hi.j || td.lo.k > td.hi.k) continue;
      const double reach = band + half * (std::fabs(td.n.x) + std::fabs(td.n.y) + std::fabs(td.n.z));
      for (int bk = td.lo.k >> kBlockLog2; bk <= td.hi.k >> kBlockLog2; ++bk)
        for (int bj = td.lo.j >> kBlockLog2; bj <= td.hi.j >> kBlockLog2; ++bj)
          for (int bi = td.lo.i >> kBlockLog2; bi <= td.hi.i >> kBlockLog2; ++bi) {
            const Vec3 centre{bi * kBlockDim + half, bj * kBlockDim + half, bk * kBlockDim + half};
            if (std::fabs(dot(td.n, centre - td.a)) > reach) continue;  // the plane misses the block's band
            out.push_back(BinKey(g.blockLinear({bi, bj, bk})) << 32 | BinKey(uint32_t(t)));
          }
    }
  }
  // The static schedule hands out contiguous triangle ranges in thread order, so the concatenation is in
  // triangle order and a stable sort by block gives (block, triangle) order, whatever the thread count.
  size_t total = 0;
  for (const auto& l : local) total += l.size();
  std::vector<BinKey> all, tmp;
  all.reserve(total);
  for (auto& l : local) {
    all.insert(all.end(), l.begin(), l.end());
    l = {};
  }
  // LSD radix sort on the block bits (stable).
  int bits = 0;
  while (bits < 40 && (uint64_t(1) << bits) < uint64_t(g.blockCount())) ++bits;
  const int passes = (bits + 11) / 12, width = passes > 0 ? (bits + passes - 1) / passes : 0;
  tmp.resize(all.size());
  std::vector<size_t> count;
  for (int pass = 0; pass < passes; ++pass) {
    const int shift = 32 + pass * width;
    const BinKey mask = (BinKey(1) << width) - 1;
    count.assign(size_t(1) << width, 0);
    for (BinKey k : all) ++count[size_t((k >> shift) & mask)];
    size_t sum = 0;
    for (auto& c : count) {
      const size_t n = c;
      c = sum;
      sum += n;
    }
    for (BinKey k : all) tmp[count[size_t((k >> shift) & mask)]++] = k;
    all.swap(tmp);
  }
  return all;
}

// ceil of a value >= 0 (std::ceil is a library call without SSE4.1). Interval ends below are clipped to
// the sample range [0, dims), so a truncating conversion is floor and this is ceil.
inline int ceilNonNegative(double v) {
  const int t = int(v);
  return t + (double(t) < v);
}

// Squared distance from p to the segment v .. v + e (invLen2 = 1 / |e|^2).
inline double segmentDistance2(const Vec3& p, const Vec3& v, const Vec3& e, double invLen2) {
  const Vec3 w = p - v;
  const double t = std::clamp(dot(w, e) * invLen2, 0.0, 1.0);
  return length2(w - e * t);
}

// Unsigned distance (index units, capped at `band`) of the 512 samples of one leaf.
void leafDistances(const Coord& block, const std::vector<TriData>& tris, const BinKey* first, const BinKey* last,
                   double band, float* out) {
  double best[kBlockVoxels];
  std::fill(std::begin(best), std::end(best), band * band);
  const Coord base{block.i * kBlockDim, block.j * kBlockDim, block.k * kBlockDim};
  // Samples whose prism bound reaches `band` cannot improve on the initial best; the row ranges below
  // drop them with a small margin (the per-sample test is what decides).
  const double lim = band * (1 + 1e-9) + 1e-9;
  for (auto it = first; it != last; ++it) {
    const TriData& td = tris[size_t(keyTriangle(*it))];
    Coord lo, hi;
    for (int ax = 0; ax < 3; ++ax) {
      lo[ax] = std::max(td.lo[ax], base[ax]) - base[ax];
      hi[ax] = std::min(td.hi[ax], base[ax] + kBlockDim - 1) - base[ax];
    }
    if (!td.prism) {
      for (int z = lo.k; z <= hi.k; ++z)
        for (int y = lo.j; y <= hi.j; ++y)
          for (int x = lo.i; x <= hi.i; ++x) {
            const Vec3 p{double(base.i + x), double(base.j + y), double(base.k + z)};
            double& b = best[localIndex(x, y, z)];
            b = std::min(b, detail::pointTriangleDistance2(p, td.a, td.b, td.c));
          }
      continue;
    }
    // The five bounds f_k(p) = A_k . p - off_k (plane from either side, three sides) must all stay
    // below lim: clip z to where that is possible anywhere in the box, then y per z, then x per row.
    const Vec3 A[5] = {td.n, -td.n, td.m[0], td.m[1], td.m[2]};
    const double off[5] = {td.planeOff, -td.planeOff, td.sideOff[0], td.sideOff[1], td.sideOff[2]};
    const double gx0 = base.i + lo.i, gx1 = base.i + hi.i, gy0 = base.j + lo.j, gy1 = base.j + hi.j;
    // Keeps the interval [l, h] of t where f0 + ft * t < lim (t global; rt = 1 / ft).
    auto clip = [lim](double f0, double ft, double rt, double& l, double& h) {
      if (ft > 0) {
        h = std::min(h, (lim - f0) * rt);
      } else if (ft < 0) {
        l = std::max(l, (lim - f0) * rt);
      } else if (!(f0 < lim)) {
        h = -1e300;
      }
    };
    const double reach = td.radius + lim, reach2 = reach * reach;
    const Vec3 ctr = td.centre;
    double zl = std::max(double(base.k + lo.k), ctr.z - reach), zh = std::min(double(base.k + hi.k), ctr.z + reach);
    for (int k = 0; k < 5; ++k)
      clip(std::min(A[k].x * gx0, A[k].x * gx1) + std::min(A[k].y * gy0, A[k].y * gy1) - off[k], A[k].z, td.inv[k].z,
           zl, zh);
    if (!(zl <= zh)) continue;
    const Vec3 n = td.n, m0 = td.m[0], m1 = td.m[1], m2 = td.m[2];
    for (int gzi = ceilNonNegative(zl), gzEnd = int(zh); gzi <= gzEnd; ++gzi) {
      const double gz = double(gzi);
      const int z = gzi - base.k;
      const double rz2 = reach2 - (gz - ctr.z) * (gz - ctr.z);
      if (!(rz2 >= 0)) continue;
      const double ry = std::sqrt(rz2);
      double yl = std::max(gy0, ctr.y - ry), yh = std::min(gy1, ctr.y + ry);
      for (int k = 0; k < 5; ++k)
        clip(std::min(A[k].x * gx0, A[k].x * gx1) + A[k].z * gz - off[k], A[k].y, td.inv[k].y, yl, yh);
      if (!(yl <= yh)) continue;
      for (int gyi = ceilNonNegative(yl), gyEnd = int(yh); gyi <= gyEnd; ++gyi) {
        const double gy = double(gyi);
        const int y = gyi - base.j;
        // Along the row each bound is linear in the global x: f(gx) = f0 + fx * gx.
        const double cp = n.y * gy + n.z * gz - td.planeOff;
        const double c0 = m0.y * gy + m0.z * gz - td.sideOff[0];
        const double c1 = m1.y * gy + m1.z * gz - td.sideOff[1];
        const double c2 = m2.y * gy + m2.z * gz - td.sideOff[2];
        const double ryz2 = rz2 - (gy - ctr.y) * (gy - ctr.y);
        if (!(ryz2 >= 0)) continue;
        const double rx = std::sqrt(ryz2);
        double xl = std::max(gx0, ctr.x - rx), xh = std::min(gx1, ctr.x + rx);
        clip(cp, n.x, td.inv[0].x, xl, xh);
        clip(-cp, -n.x, td.inv[1].x, xl, xh);
        clip(c0, m0.x, td.inv[2].x, xl, xh);
        clip(c1, m1.x, td.inv[3].x, xl, xh);
        clip(c2, m2.x, td.inv[4].x, xl, xh);
        if (!(xl <= xh)) continue;
        const int x0 = ceilNonNegative(xl) - base.i, x1 = int(xh) - base.i;
        double* brow = best + localIndex(0, y, z);
        for (int x = x0; x <= x1; ++x) {
          const double gx = double(base.i + x);
          const double pl = cp + n.x * gx;
          const double s0 = c0 + m0.x * gx, s1 = c1 + m1.x * gx, s2 = c2 + m2.x * gx;
          const double s = std::max(std::max(s0, s1), std::max(s2, 0.0));
          double& b = brow[x];
          if (pl * pl + s * s >= b) continue;  // the prism bound is already no better
          double d2;
          if (s <= 0) {
            d2 = pl * pl;  // projects into the triangle
          } else {
            const Vec3 p{gx, gy, gz};
            d2 = b;
            if (s0 > 0) d2 = std::min(d2, segmentDistance2(p, td.a, td.edge[0], td.invLen2[0]));
            if (s1 > 0) d2 = std::min(d2, segmentDistance2(p, td.b, td.edge[1], td.invLen2[1]));
            if (s2 > 0) d2 = std::min(d2, segmentDistance2(p, td.c, td.edge[2], td.invLen2[2]));
          }
          b = std::min(b, d2);
        }
      }
    }
  }
  const double far2 = band * band;
  const float far = float(std::sqrt(far2));
  for (int n = 0; n < kBlockVoxels; ++n) out[n] = best[n] < far2 ? float(std::sqrt(best[n])) : far;
}

// Decides inside/outside at samples from up to three scanline directions, then the winding number.
class SignOracle {
 public:
  SignOracle(const TriMesh& indexMesh, const Coord& dims, bool closed) : mesh_(indexMesh) {
    axes_.push_back(std::make_unique<ScanlineWinding>(indexMesh, dims, 0));
    // A closed mesh has no holes: one direction is exact. Otherwise vote over three.
    if (!closed || axes_[0]->invalidLines() > 0) {
      axes_.push_back(std::make_unique<ScanlineWinding>(indexMesh, dims, 1));
      axes_.push_back(std::make_unique<ScanlineWinding>(indexMesh, dims, 2));
    }
  }
  // Inside/outside of the samples (xs[n], y, z), n < count, xs ascending: a sample is inside when the
  // valid lines through it agree that it is, outside when they agree that it is not, and otherwise by its
  // generalised winding number. One sweep along the first axis (x) serves the whole row.
  void insideRow(int y, int z, const int32_t* xs, int count, bool* out) const {
    constexpr int kChunk = 64;
    if (axes_.size() == 1) {  // closed mesh: the x lines alone decide
      for (int c0 = 0; c0 < count; c0 += kChunk) {
        const int nc = std::min(kChunk, count - c0);
        int w[kChunk];
        bool valid;
        axes_[0]->windingAlong(Coord{0, y, z}, xs + c0, nc, w, &valid);
        for (int k = 0; k < nc; ++k)
          out[c0 + k] =
              valid
                  ? w[k] != 0
                  : std::fabs(detail::generalisedWinding(mesh_, Vec3{double(xs[c0 + k]), double(y), double(z)})) >= 0.5;
      }
      return;
    }
    for (int c0 = 0; c0 < count; c0 += kChunk) {
      const int nc = std::min(kChunk, count - c0);
      int w[kChunk], in[kChunk], outv[kChunk];
      std::fill_n(in, nc, 0);
      std::fill_n(outv, nc, 0);
      bool valid;
      axes_[0]->windingAlong(Coord{0, y, z}, xs + c0, nc, w, &valid);
      if (valid)
        for (int k = 0; k < nc; ++k) (w[k] != 0 ? in : outv)[k]++;
      for (size_t a = 1; a < axes_.size(); ++a)
        for (int k = 0; k < nc; ++k) {
          const int wk = axes_[a]->windingAt(Coord{xs[c0 + k], y, z}, &valid);
          if (valid) (wk != 0 ? in : outv)[k]++;
        }
      for (int k = 0; k < nc; ++k) {
        if (in[k] > 0 && outv[k] == 0) {
          out[c0 + k] = true;
        } else if (outv[k] > 0 && in[k] == 0) {
          out[c0 + k] = false;
        } else {
          const Vec3 p{double(xs[c0 + k]), double(y), double(z)};
          out[c0 + k] = std::fabs(detail::generalisedWinding(mesh_, p)) >= 0.5;
        }
      }
    }
  }

 private:
  const TriMesh& mesh_;
  std::vector<std::unique_ptr<ScanlineWinding>> axes_;
};

TriMesh toIndexSpace(const TriMesh& m, const SdfGrid& g) {
  TriMesh out = m;
  for (auto& v : out.vertices) v = g.indexOf(v);
  return out;
}

}  // namespace

void rasteriseMesh(const TriMesh& mesh, SdfGrid& grid, const ProgressFn& progress) {
  auto report = [&](double f) {
    if (progress) progress("rasterise", f);
  };
  detail::PreparedMesh prep = detail::prepareMesh(mesh, "mesh");
  const TriMesh im = toIndexSpace(prep.mesh, grid);
  const double band = grid.bandwidth();
  const auto tris = triangleData(im, grid, band);
  const auto pairs = binTriangles(tris, grid, band);
  report(0.1);

  std::vector<int64_t> leaves;
  std::vector<size_t> start;
  for (size_t n = 0; n < pairs.size(); ++n)
    if (n == 0 || keyBlock(pairs[n]) != keyBlock(pairs[n - 1])) {
      leaves.push_back(keyBlock(pairs[n]));
      start.push_back(n);
    }
  start.push_back(pairs.size());
  grid.setLeaves(leaves);
  report(0.2);

  const SignOracle sign(im, grid.voxelDims(), prep.closed());
  report(0.4);
  const float h = float(grid.voxelSize()), bg = grid.background();
#pragma omp parallel for schedule(dynamic, 4) if (leaves.size() > 16)
  for (int64_t s = 0; s < int64_t(leaves.size()); ++s) {
    const Coord b = grid.leafBlock(int32_t(s));
    float* v = grid.leaf(int32_t(s)).v;
    leafDistances(b, tris, pairs.data() + start[size_t(s)], pairs.data() + start[size_t(s) + 1], band, v);
    int32_t xs[kBlockDim];
    for (int x = 0; x < kBlockDim; ++x) xs[x] = b.i * kBlockDim + x;
    bool in[kBlockDim];
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y) {
        sign.insideRow(b.j * kBlockDim + y, b.k * kBlockDim + z, xs, kBlockDim, in);
        for (int x = 0; x < kBlockDim; ++x) {
          float& val = v[localIndex(x, y, z)];
          const float d = std::min(val * h, bg);
          val = in[x] ? -d : d;
        }
      }
  }
  report(0.8);
  // Blocks without a leaf hold no surface: one sample (the block's lowest corner) decides the whole
  // tile. One sweep per row of blocks along x.
  const Coord nb = grid.blockDims();
#pragma omp parallel for schedule(dynamic, 16) if (grid.blockCount() > 65536)
  for (int64_t r = 0; r < int64_t(nb.j) * nb.k; ++r) {
    const int bj = int(r % nb.j), bk = int(r / nb.j);
    int32_t xs[64], bi[64];
    bool in[64];
    int count = 0;
    auto flush = [&] {
      sign.insideRow(bj * kBlockDim, bk * kBlockDim, xs, count, in);
      for (int n = 0; n < count; ++n) grid.setTile({bi[n], bj, bk}, in[n]);
      count = 0;
    };
    for (int i = 0; i < nb.i; ++i) {
      if (grid.slot({i, bj, bk}) >= 0) continue;
      bi[count] = i;
      xs[count++] = i * kBlockDim;
      if (count == 64) flush();
    }
    if (count > 0) flush();
  }
  grid.compact();
  report(1.0);
}

SdfGrid rasterise(const TriMesh& mesh, const LatticeOptions& opt, const ProgressFn& progress) {
  if (mesh.triangles.empty()) throw Error("mesh", "mesh has no triangles");
  if (!mesh.hasArea())
    throw Error("mesh", "all triangles are degenerate (zero area): there is no surface to rasterise");
  SdfGrid g = makeLattice(mesh.bounds(), opt);
  rasteriseMesh(mesh, g, progress);
  return g;
}

}  // namespace lm
