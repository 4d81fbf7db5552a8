#include "levelmorph/target_field.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "levelmorph/error.h"
#include "levelmorph/rasterise.h"

namespace lm {

namespace {

// All mesh leaves of a solid, transformed into world space (a solid may hold several). Iterative and
// only through subtrees holding a mesh: a tree may be 100k nodes deep.
void collectMeshes(const Solid& root, TriMesh& out) {
  std::vector<std::pair<const Solid*, Similarity>> todo{{&root, Similarity{}}};
  while (!todo.empty()) {
    const auto [s, xf] = todo.back();
    todo.pop_back();
    const Solid::Node& n = s->node();
    if (n.kind == SolidKind::Mesh) {
      TriMesh m = *n.mesh;
      for (auto& v : m.vertices) v = xf.apply(v);
      out.append(m);
    } else if (n.kind == SolidKind::Transform) {
      todo.push_back({&n.children[0], n.xf.then(xf)});
    } else {
      // Reversed onto the stack: the meshes are appended in the tree's left-to-right order.
      for (auto it = n.children.rbegin(); it != n.children.rend(); ++it)
        if (!it->analytic()) todo.push_back({&*it, xf});
    }
  }
}

// True when every leaf is a mesh (transforms and unions of meshes are fine: the BVH holds them all and
// the rasterised grid gives the union's sign).
bool meshOnly(const Solid& root) {
  std::vector<const Solid*> todo{&root};
  while (!todo.empty()) {
    const Solid::Node& n = todo.back()->node();
    todo.pop_back();
    if (n.kind == SolidKind::Mesh) continue;
    if (n.kind != SolidKind::Transform && n.kind != SolidKind::Union) return false;
    for (const Solid& c : n.children) todo.push_back(&c);
  }
  return true;
}

}  // namespace

TargetField::TargetField(const Solid& target, const SdfGrid& lattice)
    : solid_(target), analytic_(target.analytic()), grid_(lattice) {
  rasteriseSolid(target, grid_);
  if (!analytic_) {
    if (!meshOnly(target))
      throw Error("target",
                  "CSG that mixes meshes and primitives is not supported as a morph target yet; "
                  "extract it to an STL first (levelmorph extract) and morph to that");
    TriMesh all;
    collectMeshes(target, all);
    bvh_ = TriangleBvh(all);
  }
}

const SdfGrid& TargetField::grid() const {
  if (released_) throw Error("morph", "internal: the target's band was released");
  return grid_;
}

void TargetField::releaseBand() {
  if (!analytic_) return;
  grid_ = SdfGrid(grid_.origin(), grid_.voxelSize(), grid_.blockDims(), grid_.bandwidth());  // the lattice only
  released_ = true;
}

void TargetField::computeBlock(int64_t linear, float* out) const {
  const Coord b = grid_.blockCoord(linear);
  if (analytic_) {  // one batch: the solid's tree is walked once per block
    Vec3 p[kBlockVoxels];
    double d[kBlockVoxels];
    for (int l = 0; l < kBlockVoxels; ++l)
      p[l] =
          grid_.worldOf(Coord{b.i * kBlockDim + (l & 7), b.j * kBlockDim + ((l >> 3) & 7), b.k * kBlockDim + (l >> 6)});
    solid_.distances(p, kBlockVoxels, d);
    for (int l = 0; l < kBlockVoxels; ++l) out[l] = float(d[l]);
    return;
  }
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
  if (blocks.empty()) return;
  if (cache_.empty()) {
    cache_.resize(grid_.blockCount());
    maxAbs_.assign(grid_.blockCount(), 0.0f);
  }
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

float TargetField::sample(const Coord& ijk) const {
  const Coord b{ijk.i >> kBlockLog2, ijk.j >> kBlockLog2, ijk.k >> kBlockLog2};
  constexpr int m = kBlockDim - 1;
  const int64_t linear = grid_.blockLinear(b);
  if (const float* v = block(linear)) return v[localIndex(ijk.i & m, ijk.j & m, ijk.k & m)];
  if (analytic_) return float(solid_.distance(grid_.worldOf(ijk)));
  float v[kBlockVoxels];
  computeBlock(linear, v);
  return v[localIndex(ijk.i & m, ijk.j & m, ijk.k & m)];
}

void TargetField::samples(const Coord* ijk, size_t count, float* out) const {
  if (!analytic_ || !cache_.empty()) {  // from the cache where it is there
    for (size_t n = 0; n < count; ++n) out[n] = sample(ijk[n]);
    return;
  }
  constexpr size_t kBatch = 256;
  Vec3 p[kBatch];
  double d[kBatch];
  for (size_t from = 0; from < count; from += kBatch) {
    const size_t m = std::min(kBatch, count - from);
    for (size_t n = 0; n < m; ++n) p[n] = grid_.worldOf(ijk[from + n]);
    solid_.distances(p, m, d);
    for (size_t n = 0; n < m; ++n) out[from + n] = float(d[n]);
  }
}

float TargetField::blockBound(int64_t linear) const {
  if (cached(linear)) return maxAbs_[size_t(linear)];
  if (!analytic_) {
    float v[kBlockVoxels], m = 0;
    computeBlock(linear, v);
    for (float x : v) m = std::max(m, std::fabs(x));
    return m;
  }
  const Coord b = grid_.blockCoord(linear);
  constexpr double half = 0.5 * (kBlockDim - 1);
  const Vec3 centre = grid_.worldOf(Vec3{b.i * kBlockDim + half, b.j * kBlockDim + half, b.k * kBlockDim + half});
  const double d = std::fabs(solid_.distance(centre)) + std::sqrt(3.0) * half * grid_.voxelSize();
  return std::nextafter(float(d), std::numeric_limits<float>::infinity());  // round up: a bound
}

}  // namespace lm
