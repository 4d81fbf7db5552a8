#include "levelmorph/target_field.h"

#include <cmath>

#include "levelmorph/error.h"
#include "levelmorph/rasterise.h"

namespace lm {

namespace {

// All mesh leaves of a solid, transformed into world space (a solid may hold several).
void collectMeshes(const Solid& s, const Similarity& xf, TriMesh& out) {
  const Solid::Node& n = s.node();
  if (n.kind == SolidKind::Mesh) {
    TriMesh m = *n.mesh;
    for (auto& v : m.vertices) v = xf.apply(v);
    out.append(m);
  } else if (n.kind == SolidKind::Transform) {
    collectMeshes(n.children[0], n.xf.then(xf), out);
  } else {
    for (const auto& c : n.children) collectMeshes(c, xf, out);
  }
}

// True when every leaf is a mesh (transforms and unions of meshes are fine: the BVH holds them all and
// the rasterised grid gives the union's sign).
bool meshOnly(const Solid& s) {
  const Solid::Node& n = s.node();
  if (n.kind == SolidKind::Mesh) return true;
  if (n.kind == SolidKind::Transform) return meshOnly(n.children[0]);
  if (n.kind == SolidKind::Union) return meshOnly(n.children[0]) && meshOnly(n.children[1]);
  return false;
}

}  // namespace

TargetField::TargetField(const Solid& target, const SdfGrid& lattice)
    : solid_(target),
      analytic_(target.analytic()),
      grid_(lattice),
      cache_(lattice.blockCount()),
      maxAbs_(lattice.blockCount(), 0.0f) {
  rasteriseSolid(target, grid_);
  if (!analytic_) {
    if (!meshOnly(target))
      throw Error("target",
                  "CSG that mixes meshes and primitives is not supported as a morph target yet; "
                  "extract it to an STL first (levelmorph extract) and morph to that");
    TriMesh all;
    collectMeshes(target, Similarity{}, all);
    bvh_ = TriangleBvh(all);
  }
}

void TargetField::computeBlock(int64_t linear, float* out) const {
  const Coord b = grid_.blockCoord(linear);
  const int32_t s = grid_.slotLinear(linear);
  const float bg = grid_.background();
  // hint: an upper bound on this sample's distance, from the previous sample's distance plus the
  // distance between the two samples (distance functions are 1-Lipschitz).
  double hint = 1e300;
  Vec3 prev{};
  for (int z = 0; z < kBlockDim; ++z)
    for (int y = 0; y < kBlockDim; ++y)
      for (int x = 0; x < kBlockDim; ++x) {
        const Coord c{b.i * kBlockDim + x, b.j * kBlockDim + y, b.k * kBlockDim + z};
        const Vec3 p = grid_.worldOf(c);
        const int l = localIndex(x, y, z);
        if (analytic_) {
          out[l] = float(solid_.distance(p));
          continue;
        }
        const float band = s >= 0 ? grid_.leaf(s).v[l] : (s == SdfGrid::kInsideTile ? -bg : bg);
        const double bound = hint + length(p - prev);
        prev = p;
        if (std::fabs(band) < bg) {  // the rasteriser's exact value
          out[l] = band;
          hint = std::fabs(band);
          continue;
        }
        const double d = bvh_.distance(p, bound * (1 + 1e-12) + 1e-300);
        hint = d;
        out[l] = float(band < 0 ? -d : d);
      }
}

void TargetField::ensure(const std::vector<int64_t>& blocks) {
  std::vector<int64_t> todo;
  for (int64_t l : blocks)
    if (!cache_[size_t(l)]) todo.push_back(l);
  std::vector<std::unique_ptr<Block>> fresh(todo.size());
#pragma omp parallel for schedule(dynamic, 4)
  for (int64_t n = 0; n < int64_t(todo.size()); ++n) {
    fresh[size_t(n)] = std::make_unique<Block>();
    float* v = fresh[size_t(n)]->v;
    computeBlock(todo[size_t(n)], v);
    float m = 0;
    for (int s = 0; s < kBlockVoxels; ++s) m = std::max(m, std::fabs(v[s]));
    maxAbs_[size_t(todo[size_t(n)])] = m;
  }
  for (size_t n = 0; n < todo.size(); ++n) cache_[size_t(todo[n])] = std::move(fresh[n]);
}

size_t TargetField::cachedBlocks() const {
  size_t n = 0;
  for (const auto& c : cache_) n += c != nullptr;
  return n;
}

}  // namespace lm
