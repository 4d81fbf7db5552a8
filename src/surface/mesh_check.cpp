// Mesh checks. The edge table is a bucket sort (CSR) keyed by the smaller vertex of each undirected edge,
// each bucket then sorted by the larger vertex: linear memory (8 bytes per half-edge) and time, so meshes
// of tens of millions of triangles are fine. Sums are accumulated sequentially in triangle order, so the
// results do not depend on the thread count.
#include "levelmorph/mesh_check.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "levelmorph/error.h"

namespace lm {

namespace {

void checkIndices(const TriMesh& mesh) {
  const int64_t nv = int64_t(mesh.vertices.size());
  if (mesh.triangles.size() > size_t(std::numeric_limits<int32_t>::max()))
    throw Error("mesh", "more than 2^31 triangles");
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int32_t v : mesh.triangles[t])
      if (uint64_t(int64_t(v)) >= uint64_t(nv))  // one test: negative ids wrap beyond nv
        throw Error("mesh", "triangle " + std::to_string(t) + " refers to vertex " + std::to_string(v) +
                                ", but there are only " + std::to_string(nv) + " vertices");
}

// Union-find over the caller's array; roots are the smallest member, so shells do not depend on order.
struct UnionFind {
  uint32_t* parent;
  UnionFind(uint32_t* p, size_t n) : parent(p) { std::iota(p, p + n, 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];  // path halving
      x = parent[x];
    }
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// At least n elements of v, whose values the caller overwrites. A reused buffer keeps its pages; a new
// one gets an eighth more room, so frames that grow slowly do not reallocate every time.
template <class T>
T* atLeast(std::vector<T>& v, size_t n) {
  if (v.size() < n) {
    std::vector<T>().swap(v);  // nothing to copy
    v.resize(n + n / 8);
  }
  return v.data();
}

// f(a, b) for the triangle's directed edges, last first: the reverse fill of the buckets then puts each
// triangle's half-edges in corner order.
template <class F>
void forEdges(const std::array<int32_t, 3>& t, F&& f) {
  f(t[2], t[0]);
  f(t[1], t[2]);
  f(t[0], t[1]);
}

// A vertex's bucket holds about six half-edges on a typical mesh: insertion sort beats std::sort's set-up
// there, and std::sort keeps large buckets (fans of hundreds of triangles) from going quadratic.
void sortSmall(uint64_t* first, uint64_t* last) {
  if (last - first > 32) return std::sort(first, last);
  for (uint64_t* i = first + (first != last); i < last; ++i) {
    const uint64_t x = *i;
    uint64_t* j = i;
    for (; j != first && j[-1] > x; --j) *j = j[-1];
    *j = x;
  }
}

}  // namespace

MeshStats analyse(const TriMesh& mesh) {
  AnalyseBuffers buffers;
  return analyse(mesh, buffers);
}

MeshStats analyse(const TriMesh& mesh, AnalyseBuffers& buffers) {
  checkIndices(mesh);
  MeshStats st;
  st.vertices = mesh.vertices.size();
  st.triangles = mesh.triangles.size();
  st.bounds = mesh.bounds();
  const size_t nv = mesh.vertices.size(), nt = mesh.triangles.size();
  if (nt == 0) return st;

  // Volume relative to the box centre: the divergence theorem holds for any reference point of a closed
  // mesh, and a nearby one avoids cancellation far from the origin.
  const Vec3 ref = st.bounds.center();
  double vol = 0, area = 0;
  for (const auto& t : mesh.triangles) {
    const Vec3 a = mesh.vertices[size_t(t[0])], b = mesh.vertices[size_t(t[1])], c = mesh.vertices[size_t(t[2])];
    const Vec3 ra = a - ref, rb = b - ref, rc = c - ref;
    vol += dot(ra, cross(rb, rc));
    const Vec3 n = cross(b - a, c - a);
    const double n2 = length(n);
    area += n2;
    // Degenerate: a repeated index, or an area that is zero relative to the triangle's size (collinear or
    // coincident corners, up to rounding).
    const double l2 = std::max({length2(b - a), length2(c - b), length2(a - c)});
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0] || n2 <= 1e-12 * l2) ++st.degenerateTriangles;
  }
  st.volume = vol / 6.0;
  st.area = area / 2.0;

  // Half-edges bucketed by their smaller vertex. Edges from a vertex to itself (repeated indices) are not
  // edges and are left out.
  // start[v] counts v's half-edges, then (prefix sums) marks the end of v's bucket, and the scatter
  // below, which fills each bucket from its end, leaves it at the bucket's beginning.
  size_t* start = atLeast(buffers.start, nv + 1);
  char* referenced = atLeast(buffers.referenced, nv);
  std::fill(start, start + nv + 1, size_t(0));
  std::fill(referenced, referenced + nv, char(0));
  for (const auto& t : mesh.triangles)
    forEdges(t, [&](int32_t a, int32_t b) {
      referenced[size_t(a)] = 1;
      if (a != b) ++start[size_t(std::min(a, b))];
    });
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  // One word per half-edge, (larger vertex << 32) | (triangle * 2 + 1 if traversed from larger to smaller):
  // the words are unique, so sorting a bucket groups each edge's uses in one order, whatever the fill order.
  uint64_t* he = atLeast(buffers.halfEdges, start[nv]);
  for (size_t t = nt; t-- > 0;)  // backwards, so buckets come out nearly sorted for the insertion sort
    forEdges(mesh.triangles[t], [&](int32_t a, int32_t b) {
      if (a == b) return;
      const int32_t lo = std::min(a, b), hi = std::max(a, b);
      he[--start[size_t(lo)]] = uint64_t(uint32_t(hi)) << 32 | (uint32_t(t) * 2u + (a > b ? 1u : 0u));
    });

  UnionFind uf(atLeast(buffers.parent, nt), nt);
  size_t edges = 0;
  for (size_t v = 0; v < nv; ++v) {
    uint64_t* first = he + start[v];
    uint64_t* last = he + start[v + 1];
    sortSmall(first, last);
    for (const uint64_t* g = first; g != last;) {
      const uint64_t other = *g >> 32;
      const uint64_t* e = g + 1;
      while (e != last && *e >> 32 == other) ++e;
      const size_t uses = size_t(e - g);
      ++edges;
      if (uses == 1) {
        ++st.boundaryEdges;
      } else if (uses == 2) {
        if ((g[0] & 1u) == (g[1] & 1u)) ++st.inconsistentEdges;
      } else {
        ++st.nonManifoldEdges;
      }
      for (const uint64_t* h = g + 1; h != e; ++h) uf.unite(uint32_t(*g) >> 1, uint32_t(*h) >> 1);
      g = e;
    }
  }
  for (size_t t = 0; t < nt; ++t)
    if (uf.find(uint32_t(t)) == t) ++st.shells;
  const int64_t usedVertices = std::count(referenced, referenced + nv, char(1));
  st.eulerCharacteristic = usedVertices - int64_t(edges) + int64_t(nt);
  // Each closed orientable shell contributes 2 - 2g to chi. On a mesh that is not watertight the value
  // is still computed by the same formula but means nothing.
  st.genus = (2 * int64_t(st.shells) - st.eulerCharacteristic) / 2;
  return st;
}

TriMesh weld(const TriMesh& mesh) {
  checkIndices(mesh);
  const size_t nv = mesh.vertices.size();
  std::vector<char> referenced(nv, 0);
  for (const auto& t : mesh.triangles)
    for (int32_t v : t) referenced[size_t(v)] = 1;
  std::vector<int32_t> order;
  order.reserve(nv);
  for (size_t v = 0; v < nv; ++v)
    if (referenced[v]) {
      if (!isFinite(mesh.vertices[v]))
        throw Error("mesh", "vertex " + std::to_string(v) + " has a coordinate that is not a finite number");
      order.push_back(int32_t(v));
    }
  const auto& P = mesh.vertices;
  auto less = [&](int32_t a, int32_t b) {
    const Vec3 &p = P[size_t(a)], &q = P[size_t(b)];
    if (p.x != q.x) return p.x < q.x;
    if (p.y != q.y) return p.y < q.y;
    if (p.z != q.z) return p.z < q.z;
    return a < b;
  };
  std::sort(order.begin(), order.end(), less);
  // Representative of each position: its lowest original index (first in each run of equal positions).
  std::vector<int32_t> rep(nv, -1);
  for (size_t n = 0; n < order.size(); ++n) {
    const bool same = n > 0 && P[size_t(order[n])] == P[size_t(order[n - 1])];
    rep[size_t(order[n])] = same ? rep[size_t(order[n - 1])] : order[n];
  }
  // New ids in order of first use by the triangles: deterministic and cache-friendly.
  TriMesh out;
  std::vector<int32_t> id(nv, -1);
  out.triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    std::array<int32_t, 3> nt;
    for (int k = 0; k < 3; ++k) {
      const int32_t r = rep[size_t(t[size_t(k)])];
      if (id[size_t(r)] < 0) {
        id[size_t(r)] = int32_t(out.vertices.size());
        out.vertices.push_back(P[size_t(r)]);
      }
      nt[size_t(k)] = id[size_t(r)];
    }
    out.triangles.push_back(nt);
  }
  return out;
}

}  // namespace lm
