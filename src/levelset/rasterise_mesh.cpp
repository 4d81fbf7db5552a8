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

struct TriData {
  Vec3 a, b, c, n;  // index space; n unit normal
  Coord lo, hi;     // sample range within `band` of the triangle (clamped to the domain)
};

std::vector<TriData> triangleData(const TriMesh& m, const SdfGrid& g, double band) {
  std::vector<TriData> out(m.triangles.size());
  const Coord d = g.voxelDims();
#pragma omp parallel for schedule(static)
  for (int64_t t = 0; t < int64_t(m.triangles.size()); ++t) {
    const auto& tri = m.triangles[size_t(t)];
    TriData& td = out[size_t(t)];
    td.a = m.vertices[size_t(tri[0])];
    td.b = m.vertices[size_t(tri[1])];
    td.c = m.vertices[size_t(tri[2])];
    td.n = normalize(cross(td.b - td.a, td.c - td.a));
    Vec3 lo = vmin(vmin(td.a, td.b), td.c), hi = vmax(vmax(td.a, td.b), td.c);
    for (int ax = 0; ax < 3; ++ax) {
      td.lo[ax] = int32_t(std::clamp(std::ceil(lo[ax] - band), 0.0, double(d[ax] - 1)));
      td.hi[ax] = int32_t(std::clamp(std::floor(hi[ax] + band), -1.0, double(d[ax] - 1)));
    }
  }
  return out;
}

// (block, triangle) pairs for every block that may hold samples within `band` of the triangle, sorted.
std::vector<std::pair<int64_t, int32_t>> binTriangles(const std::vector<TriData>& tris, const SdfGrid& g, double band) {
  const int nthreads = omp_get_max_threads();
  std::vector<std::vector<std::pair<int64_t, int32_t>>> local(static_cast<size_t>(nthreads));
  const double half = 0.5 * (kBlockDim - 1);
#pragma omp parallel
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
            out.push_back({g.blockLinear({bi, bj, bk}), int32_t(t)});
          }
    }
  }
  std::vector<std::pair<int64_t, int32_t>> all;
  for (auto& l : local) all.insert(all.end(), l.begin(), l.end());
  std::sort(all.begin(), all.end());  // deterministic whatever the thread count
  return all;
}

// Unsigned distance (index units, capped at `band`) of the 512 samples of one leaf.
void leafDistances(const Coord& block, const std::vector<TriData>& tris, const std::pair<int64_t, int32_t>* first,
                   const std::pair<int64_t, int32_t>* last, double band, float* out) {
  double best[kBlockVoxels];
  std::fill(std::begin(best), std::end(best), band * band);
  const Coord base{block.i * kBlockDim, block.j * kBlockDim, block.k * kBlockDim};
  for (auto it = first; it != last; ++it) {
    const TriData& td = tris[size_t(it->second)];
    Coord lo, hi;
    for (int ax = 0; ax < 3; ++ax) {
      lo[ax] = std::max(td.lo[ax], base[ax]) - base[ax];
      hi[ax] = std::min(td.hi[ax], base[ax] + kBlockDim - 1) - base[ax];
    }
    for (int z = lo.k; z <= hi.k; ++z)
      for (int y = lo.j; y <= hi.j; ++y)
        for (int x = lo.i; x <= hi.i; ++x) {
          const Vec3 p{double(base.i + x), double(base.j + y), double(base.k + z)};
          double& b = best[localIndex(x, y, z)];
          const double plane = dot(td.n, p - td.a);
          if (plane * plane >= b) continue;  // the plane is already farther than the best triangle
          b = std::min(b, detail::pointTriangleDistance2(p, td.a, td.b, td.c));
        }
  }
  for (int n = 0; n < kBlockVoxels; ++n) out[n] = float(std::sqrt(best[n]));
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
  bool inside(const Coord& s) const {
    int in = 0, out = 0;
    for (const auto& a : axes_) {
      bool valid;
      int w = a->windingAt(s, &valid);
      if (valid) (w != 0 ? in : out)++;
    }
    if (in > 0 && out == 0) return true;
    if (out > 0 && in == 0) return false;
    const Vec3 p{double(s.i), double(s.j), double(s.k)};
    return std::fabs(detail::generalisedWinding(mesh_, p)) >= 0.5;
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
    if (n == 0 || pairs[n].first != pairs[n - 1].first) {
      leaves.push_back(pairs[n].first);
      start.push_back(n);
    }
  start.push_back(pairs.size());
  grid.setLeaves(leaves);
  report(0.2);

  const SignOracle sign(im, grid.voxelDims(), prep.closed());
  report(0.4);
  const float h = float(grid.voxelSize()), bg = grid.background();
#pragma omp parallel for schedule(dynamic, 4)
  for (int64_t s = 0; s < int64_t(leaves.size()); ++s) {
    const Coord b = grid.leafBlock(int32_t(s));
    float* v = grid.leaf(int32_t(s)).v;
    leafDistances(b, tris, pairs.data() + start[size_t(s)], pairs.data() + start[size_t(s) + 1], band, v);
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x) {
          float& val = v[localIndex(x, y, z)];
          const float d = std::min(val * h, bg);
          const Coord c{b.i * kBlockDim + x, b.j * kBlockDim + y, b.k * kBlockDim + z};
          val = sign.inside(c) ? -d : d;
        }
  }
  report(0.8);
  // Blocks without a leaf hold no surface: one sample decides the whole tile.
  const int64_t nb = int64_t(grid.blockCount());
#pragma omp parallel for schedule(static)
  for (int64_t l = 0; l < nb; ++l) {
    if (grid.slotLinear(l) >= 0) continue;
    const Coord b = grid.blockCoord(l);
    grid.setTile(b, sign.inside({b.i * kBlockDim, b.j * kBlockDim, b.k * kBlockDim}));
  }
  grid.compact();
  report(1.0);
}

SdfGrid rasterise(const TriMesh& mesh, const LatticeOptions& opt, const ProgressFn& progress) {
  if (mesh.triangles.empty()) throw Error("mesh", "mesh has no triangles");
  SdfGrid g = makeLattice(mesh.bounds(), opt);
  rasteriseMesh(mesh, g, progress);
  return g;
}

}  // namespace lm
