#include "levelmorph/triangle_bvh.h"

#include <algorithm>
#include <cmath>

#include "triangle_distance.h"

namespace lm {

namespace {
constexpr int kLeafSize = 4;

double boxDistance2(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double e = p[a] < lo[a] ? lo[a] - p[a] : (p[a] > hi[a] ? p[a] - hi[a] : 0);
    d2 += e * e;
  }
  return d2;
}
}  // namespace

TriangleBvh::TriangleBvh(const TriMesh& m) {
  tris_.reserve(m.triangles.size());
  for (const auto& t : m.triangles)
    tris_.push_back({m.vertices[size_t(t[0])], m.vertices[size_t(t[1])], m.vertices[size_t(t[2])]});
  if (tris_.empty()) return;
  nodes_.reserve(2 * tris_.size() / kLeafSize + 2);
  build(0, int32_t(tris_.size()), 0);
}

// Median split on the longest axis of the centroid box. nth_element is deterministic for a given input
// order, so the tree (and every query) is the same on every run.
int32_t TriangleBvh::build(int32_t first, int32_t count, int depth) {
  const int32_t self = int32_t(nodes_.size());
  nodes_.push_back({});
  BBox box, cbox;
  for (int32_t n = first; n < first + count; ++n) {
    const Tri& t = tris_[size_t(n)];
    box.add(t.a);
    box.add(t.b);
    box.add(t.c);
    cbox.add((t.a + t.b + t.c) / 3.0);
  }
  nodes_[size_t(self)].lo = box.lo;
  nodes_[size_t(self)].hi = box.hi;
  if (count <= kLeafSize || depth > 60) {
    nodes_[size_t(self)].first = first;
    nodes_[size_t(self)].count = count;
    return self;
  }
  const Vec3 ext = cbox.size();
  const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
  const int32_t half = count / 2;
  auto key = [axis](const Tri& t) { return t.a[axis] + t.b[axis] + t.c[axis]; };
  std::nth_element(tris_.begin() + first, tris_.begin() + first + half, tris_.begin() + first + count,
                   [&](const Tri& x, const Tri& y) { return key(x) < key(y); });
  build(first, half, depth + 1);
  const int32_t right = build(first + half, count - half, depth + 1);
  nodes_[size_t(self)].first = right;
  nodes_[size_t(self)].count = 0;
  return self;
}

double TriangleBvh::distance(const Vec3& p, double hint) const {
  if (nodes_.empty()) return 1e300;
  double best = hint < 1e300 ? hint * hint : 1e300;
  int32_t stack[128];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node& n = nodes_[size_t(stack[--sp])];
    if (boxDistance2(p, n.lo, n.hi) >= best) continue;
    if (n.count > 0) {
      for (int32_t t = n.first; t < n.first + n.count; ++t) {
        const Tri& tr = tris_[size_t(t)];
        best = std::min(best, detail::pointTriangleDistance2(p, tr.a, tr.b, tr.c));
      }
      continue;
    }
    // Visit the nearer child first so the bound tightens early.
    const int32_t l = int32_t(&n - nodes_.data()) + 1, r = n.first;
    const double dl = boxDistance2(p, nodes_[size_t(l)].lo, nodes_[size_t(l)].hi);
    const double dr = boxDistance2(p, nodes_[size_t(r)].lo, nodes_[size_t(r)].hi);
    if (dl < dr) {
      if (dr < best) stack[sp++] = r;
      if (dl < best) stack[sp++] = l;
    } else {
      if (dl < best) stack[sp++] = l;
      if (dr < best) stack[sp++] = r;
    }
  }
  return std::sqrt(best);
}

}  // namespace lm
