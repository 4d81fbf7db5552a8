#include "mesh_prep.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <unordered_map>

#include "levelmorph/error.h"

namespace lm::detail {

namespace {

struct Vec3Hash {
  size_t operator()(const Vec3& v) const {
    auto h = [](double d) { return std::hash<double>()(d == 0.0 ? 0.0 : d); };  // -0 == +0
    return h(v.x) * 73856093u ^ h(v.y) * 19349663u ^ h(v.z) * 83492791u;
  }
};

void validate(const TriMesh& in, const std::string& name) {
  if (in.triangles.empty()) throw Error(name, "mesh has no triangles");
  for (const auto& v : in.vertices)
    if (!isFinite(v)) throw Error(name, "mesh has a NaN or infinite vertex coordinate");
  const auto n = int64_t(in.vertices.size());
  for (const auto& t : in.triangles)
    for (int32_t i : t)
      if (i < 0 || i >= n)
        throw Error(name, "triangle refers to vertex " + std::to_string(i) + " of " + std::to_string(n));
}

// Welds by exact position, keeping first-seen order so the result is deterministic.
TriMesh weldExact(const TriMesh& in) {
  TriMesh out;
  std::unordered_map<Vec3, int32_t, Vec3Hash> ids;
  ids.reserve(in.vertices.size());
  std::vector<int32_t> remap(in.vertices.size());
  for (size_t i = 0; i < in.vertices.size(); ++i) {
    auto [it, fresh] = ids.try_emplace(in.vertices[i], int32_t(out.vertices.size()));
    if (fresh) out.vertices.push_back(in.vertices[i]);
    remap[i] = it->second;
  }
  out.triangles.reserve(in.triangles.size());
  for (auto t : in.triangles) out.triangles.push_back({remap[size_t(t[0])], remap[size_t(t[1])], remap[size_t(t[2])]});
  return out;
}

double area2(const TriMesh& m, const std::array<int32_t, 3>& t) {
  const Vec3 &a = m.vertices[size_t(t[0])], &b = m.vertices[size_t(t[1])], &c = m.vertices[size_t(t[2])];
  return length(cross(b - a, c - a));
}

void dropDegenerateAndDuplicates(PreparedMesh& pm) {
  TriMesh& m = pm.mesh;
  std::vector<char> drop(m.triangles.size(), 0);
  std::vector<std::array<int32_t, 4>> keys;  // sorted vertex ids + original index
  keys.reserve(m.triangles.size());
  for (size_t n = 0; n < m.triangles.size(); ++n) {
    auto t = m.triangles[n];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(area2(m, t) > 0)) {
      drop[n] = 1;
      ++pm.droppedDegenerate;
      continue;
    }
    std::sort(t.begin(), t.end());
    keys.push_back({t[0], t[1], t[2], int32_t(n)});
  }
  // Same vertex set = duplicate, whatever the orientation; the first occurrence is kept.
  std::sort(keys.begin(), keys.end());
  for (size_t n = 1; n < keys.size(); ++n)
    if (std::equal(keys[n].begin(), keys[n].begin() + 3, keys[n - 1].begin())) {
      drop[size_t(keys[n][3])] = 1;
      ++pm.droppedDuplicate;
    }
  size_t w = 0;
  for (size_t n = 0; n < m.triangles.size(); ++n)
    if (!drop[n]) m.triangles[w++] = m.triangles[n];
  m.triangles.resize(w);
}

struct HalfEdge {
  int32_t lo, hi, tri;
  bool forward;  // the triangle traverses lo -> hi
};

// Half-edges sorted by (lo, hi, tri): generated in triangle order, then a stable LSD radix sort on the
// vertex pair (no comparison sort over 3 * triangles entries).
std::vector<HalfEdge> sortedHalfEdges(const TriMesh& m) {
  const size_t nt = m.triangles.size();
  std::vector<HalfEdge> edges, tmp;
  edges.reserve(nt * 3);
  for (size_t t = 0; t < nt; ++t)
    for (int e = 0; e < 3; ++e) {
      int32_t a = m.triangles[t][size_t(e)], b = m.triangles[t][size_t((e + 1) % 3)];
      edges.push_back({std::min(a, b), std::max(a, b), int32_t(t), a < b});
    }
  int bits = 0;
  while (bits < 31 && (uint64_t(1) << bits) < uint64_t(m.vertices.size())) ++bits;
  tmp.resize(edges.size());
  std::vector<size_t> count;
  // Digits of hi first, then of lo (least significant first overall).
  for (int field = 0; field < 2; ++field) {
    const int passes = (bits + 10) / 11, width = passes > 0 ? (bits + passes - 1) / passes : 0;
    for (int pass = 0; pass < passes; ++pass) {
      const int shift = pass * width;
      const uint32_t mask = (uint32_t(1) << width) - 1;
      auto digit = [&](const HalfEdge& h) { return size_t((uint32_t(field == 0 ? h.hi : h.lo) >> shift) & mask); };
      count.assign(size_t(1) << width, 0);
      for (const auto& h : edges) ++count[digit(h)];
      size_t sum = 0;
      for (auto& c : count) {
        const size_t n = c;
        c = sum;
        sum += n;
      }
      for (const auto& h : edges) tmp[count[digit(h)]++] = h;
      edges.swap(tmp);
    }
  }
  return edges;
}

void orientShells(PreparedMesh& pm) {
  TriMesh& m = pm.mesh;
  const size_t nt = m.triangles.size();
  const std::vector<HalfEdge> edges = sortedHalfEdges(m);
  // Adjacency over manifold edges: neighbour triangle and whether the two agree in orientation. A
  // triangle has three edges, so at most three manifold neighbours (kept in the order they are found).
  struct Adjacent {
    std::pair<int32_t, bool> n[3];
    int count = 0;
  };
  std::vector<Adjacent> adj(nt);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
    size_t uses = j - i;
    if (uses == 1) ++pm.boundaryEdges;
    if (uses > 2) ++pm.nonManifoldEdges;
    if (uses == 2) {
      bool agree = edges[i].forward != edges[i + 1].forward;
      Adjacent& a = adj[size_t(edges[i].tri)];
      Adjacent& b = adj[size_t(edges[i + 1].tri)];
      a.n[a.count++] = {edges[i + 1].tri, agree};
      b.n[b.count++] = {edges[i].tri, agree};
    }
    i = j;
  }
  // Breadth-first over each shell; flip[t] says whether t must be reversed relative to the shell's seed.
  std::vector<int8_t> flip(nt, -1);
  std::vector<int32_t> queue;
  for (size_t seed = 0; seed < nt; ++seed) {
    if (flip[seed] >= 0) continue;
    queue.assign(1, int32_t(seed));
    flip[seed] = 0;
    double keptArea = 0, flippedArea = 0;
    for (size_t q = 0; q < queue.size(); ++q) {
      int32_t t = queue[q];
      (flip[size_t(t)] ? flippedArea : keptArea) += area2(m, m.triangles[size_t(t)]);
      const Adjacent& at = adj[size_t(t)];
      for (int k = 0; k < at.count; ++k) {
        const auto [u, agree] = at.n[k];
        if (flip[size_t(u)] >= 0) continue;
        flip[size_t(u)] = int8_t(agree ? flip[size_t(t)] : !flip[size_t(t)]);
        queue.push_back(u);
      }
    }
    // Keep the majority orientation of the shell: reverse whichever side is smaller by area.
    const int8_t reverse = flippedArea > keptArea ? 0 : 1;
    for (int32_t t : queue) {
      if (flip[size_t(t)] == reverse) {
        std::swap(m.triangles[size_t(t)][1], m.triangles[size_t(t)][2]);
        ++pm.flipped;
      }
    }
  }
}

}  // namespace

PreparedMesh prepareMesh(const TriMesh& in, const std::string& name) {
  validate(in, name);
  PreparedMesh pm;
  pm.mesh = weldExact(in);
  dropDegenerateAndDuplicates(pm);
  if (pm.mesh.triangles.empty()) throw Error(name, "mesh has only degenerate (zero-area) triangles");
  orientShells(pm);
  return pm;
}

}  // namespace lm::detail
