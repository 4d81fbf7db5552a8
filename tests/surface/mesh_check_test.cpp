// Mesh checks on small hand-made meshes whose answers are known exactly.
#include "levelmorph/mesh_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

#include "levelmorph/error.h"
#include "test_support.h"

namespace lm {
namespace {

TriMesh tetrahedron() {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};  // CCW from outside
  return m;
}

// A torus of nu x nv quads (each split in two), closed and outward: genus 1.
TriMesh quadTorus(int nu, int nv, double R, double r) {
  TriMesh m;
  for (int u = 0; u < nu; ++u)
    for (int v = 0; v < nv; ++v) {
      double a = 2 * std::numbers::pi * u / nu, b = 2 * std::numbers::pi * v / nv;
      m.vertices.push_back({(R + r * std::cos(b)) * std::cos(a), (R + r * std::cos(b)) * std::sin(a), r * std::sin(b)});
    }
  auto id = [&](int u, int v) { return int32_t((u % nu) * nv + (v % nv)); };
  for (int u = 0; u < nu; ++u)
    for (int v = 0; v < nv; ++v) {
      m.triangles.push_back({id(u, v), id(u + 1, v), id(u + 1, v + 1)});
      m.triangles.push_back({id(u, v), id(u + 1, v + 1), id(u, v + 1)});
    }
  return m;
}

TEST(MeshCheck, EmptyMesh) {
  MeshStats s = analyse(TriMesh{});
  EXPECT_EQ(s.triangles, 0u);
  EXPECT_EQ(s.shells, 0u);
  EXPECT_FALSE(s.watertight());
}

TEST(MeshCheck, SingleTriangleHasThreeBoundaryEdges) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  MeshStats s = analyse(m);
  EXPECT_EQ(s.boundaryEdges, 3u);
  EXPECT_EQ(s.nonManifoldEdges, 0u);
  EXPECT_EQ(s.inconsistentEdges, 0u);
  EXPECT_EQ(s.shells, 1u);
  EXPECT_EQ(s.eulerCharacteristic, 1);  // 3 - 3 + 1
  EXPECT_FALSE(s.watertight());
  EXPECT_DOUBLE_EQ(s.area, 0.5);  // exact in binary; DOUBLE_EQ allows 4 ulps
  EXPECT_EQ(s.degenerateTriangles, 0u);
}

TEST(MeshCheck, TetrahedronIsClosedGenusZeroWithExactVolume) {
  MeshStats s = analyse(tetrahedron());
  EXPECT_TRUE(s.watertight());
  EXPECT_TRUE(s.oriented());
  EXPECT_EQ(s.shells, 1u);
  EXPECT_EQ(s.eulerCharacteristic, 2);
  EXPECT_EQ(s.genus, 0);
  // All intermediate products are multiples of 1/8: exact, so only the final /6 rounds (4-ulp compare).
  EXPECT_DOUBLE_EQ(s.volume, 1.0 / 6.0);
  EXPECT_NEAR(s.area, 1.5 + std::sqrt(3.0) / 2, 1e-14);  // three right triangles + one equilateral
  EXPECT_EQ(s.bounds.lo, Vec3(0, 0, 0));
  EXPECT_EQ(s.bounds.hi, Vec3(1, 1, 1));
}

TEST(MeshCheck, InvertedTetrahedronHasNegativeVolume) {
  TriMesh m = tetrahedron();
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  MeshStats s = analyse(m);
  EXPECT_TRUE(s.oriented());  // consistently inward is still consistent
  EXPECT_DOUBLE_EQ(s.volume, -1.0 / 6.0);
}

TEST(MeshCheck, TwoDisjointCubesAreTwoShells) {
  TriMesh m = test::boxMesh({0, 0, 0}, {1, 1, 1});
  m.append(test::boxMesh({2, 0, 0}, {3, 2, 1}));
  MeshStats s = analyse(m);
  EXPECT_TRUE(s.watertight());
  EXPECT_TRUE(s.oriented());
  EXPECT_EQ(s.shells, 2u);
  EXPECT_EQ(s.eulerCharacteristic, 4);
  EXPECT_EQ(s.genus, 0);
  EXPECT_NEAR(s.volume, 3.0, 1e-12);       // 1 + 2, integer corners: exact up to the final division
  EXPECT_NEAR(s.area, 6.0 + 10.0, 1e-12);  // 6 + 2 * (2 + 2 + 1)
}

TEST(MeshCheck, FlippedTriangleMakesInconsistentEdges) {
  TriMesh m = test::boxMesh({0, 0, 0}, {1, 1, 1});
  std::swap(m.triangles[3][1], m.triangles[3][2]);
  MeshStats s = analyse(m);
  EXPECT_TRUE(s.watertight());  // still closed and manifold
  EXPECT_FALSE(s.oriented());
  EXPECT_EQ(s.inconsistentEdges, 3u);  // each edge of the flipped triangle
}

TEST(MeshCheck, ThreeTrianglesOnOneEdgeAreNonManifold) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  MeshStats s = analyse(m);
  EXPECT_EQ(s.nonManifoldEdges, 1u);
  EXPECT_EQ(s.boundaryEdges, 6u);
  EXPECT_EQ(s.shells, 1u);
  EXPECT_FALSE(s.watertight());
}

TEST(MeshCheck, TorusHasGenusOne) {
  MeshStats s = analyse(quadTorus(24, 12, 1.0, 0.3));
  EXPECT_TRUE(s.watertight());
  EXPECT_TRUE(s.oriented());
  EXPECT_EQ(s.shells, 1u);
  EXPECT_EQ(s.eulerCharacteristic, 0);
  EXPECT_EQ(s.genus, 1);
  // Polyhedral torus: volume below 2 pi^2 R r^2 by a few percent at this coarse tessellation.
  EXPECT_GT(s.volume, 0.9 * 2 * std::numbers::pi * std::numbers::pi * 0.09);
  EXPECT_LT(s.volume, 2 * std::numbers::pi * std::numbers::pi * 0.09);
}

TEST(MeshCheck, UvSphereFromSupport) {
  MeshStats s = analyse(test::uvSphere(1.0, {5, 5, 5}, 2000));
  EXPECT_TRUE(s.watertight());
  EXPECT_TRUE(s.oriented());
  EXPECT_EQ(s.genus, 0);
  // Inscribed polyhedron with ~2000 triangles: volume within 2% of 4/3 pi (measured ~0.6% low).
  EXPECT_NEAR(s.volume, 4.0 / 3.0 * std::numbers::pi, 0.02 * 4.0 / 3.0 * std::numbers::pi);
}

// The edge counts, shells and Euler characteristic by the definitions: a map from each undirected edge
// to the triangles using it, and shells by repeated merging of labels.
MeshStats edgeStatsByDefinition(const TriMesh& m) {
  std::map<std::pair<int32_t, int32_t>, std::vector<std::pair<size_t, bool>>> uses;  // (triangle, lo -> hi)
  for (size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = m.triangles[t][size_t(k)], b = m.triangles[t][size_t((k + 1) % 3)];
      if (a != b) uses[{std::min(a, b), std::max(a, b)}].push_back({t, a < b});
    }
  MeshStats s;
  std::vector<size_t> label(m.triangles.size());
  std::iota(label.begin(), label.end(), size_t(0));
  for (bool changed = true; changed;) {
    changed = false;
    for (const auto& [edge, list] : uses)
      for (const auto& [t, forward] : list)
        if (label[t] > label[list[0].first] || label[list[0].first] > label[t]) {
          label[t] = label[list[0].first] = std::min(label[t], label[list[0].first]);
          changed = true;
        }
  }
  for (const auto& [edge, list] : uses) {
    s.boundaryEdges += list.size() == 1;
    s.nonManifoldEdges += list.size() > 2;
    s.inconsistentEdges += list.size() == 2 && list[0].second == list[1].second;
  }
  for (size_t t = 0; t < label.size(); ++t) s.shells += label[t] == t;
  std::vector<bool> used(m.vertices.size());
  for (const auto& t : m.triangles)
    for (int32_t v : t) used[size_t(v)] = true;
  s.eulerCharacteristic =
      std::count(used.begin(), used.end(), true) - int64_t(uses.size()) + int64_t(m.triangles.size());
  return s;
}

// Random triangle soups over few vertices (repeated edges, fans of every size, repeated indices, flipped
// and duplicated triangles) and a large fan, against the definitions.
TEST(MeshCheck, EdgeStatisticsMatchTheirDefinitions) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    TriMesh m;
    const int nv = 3 + int(rng() % 40), nt = 1 + int(rng() % 120);
    for (int v = 0; v < nv; ++v) m.vertices.push_back({double(rng() % 7), double(rng() % 7), double(rng() % 7)});
    for (int t = 0; t < nt; ++t) {
      std::array<int32_t, 3> tri;
      for (int32_t& v : tri) v = int32_t(rng() % uint32_t(trial % 2 ? nv : std::min(nv, 6)));  // dense or sparse
      m.triangles.push_back(tri);
    }
    SCOPED_TRACE(trial);
    const MeshStats got = analyse(m), want = edgeStatsByDefinition(m);
    EXPECT_EQ(got.boundaryEdges, want.boundaryEdges);
    EXPECT_EQ(got.nonManifoldEdges, want.nonManifoldEdges);
    EXPECT_EQ(got.inconsistentEdges, want.inconsistentEdges);
    EXPECT_EQ(got.shells, want.shells);
    EXPECT_EQ(got.eulerCharacteristic, want.eulerCharacteristic);
  }
  // A closed fan of 100 triangles around vertex 0 plus its cap: buckets far above the insertion-sort size.
  TriMesh fan;
  fan.vertices.push_back({0, 0, 1});
  for (int k = 0; k < 100; ++k) fan.vertices.push_back({std::cos(0.0628 * k), std::sin(0.0628 * k), 0});
  fan.vertices.push_back({0, 0, -1});
  for (int k = 0; k < 100; ++k) {
    const int32_t a = 1 + k, b = 1 + (k + 1) % 100;
    fan.triangles.push_back({0, a, b});
    fan.triangles.push_back({101, b, a});
  }
  const MeshStats s = analyse(fan), want = edgeStatsByDefinition(fan);
  EXPECT_TRUE(s.watertight());
  EXPECT_TRUE(s.oriented());
  EXPECT_EQ(s.shells, 1u);
  EXPECT_EQ(s.genus, 0);
  EXPECT_EQ(s.eulerCharacteristic, want.eulerCharacteristic);
}

TEST(MeshCheck, DegenerateTriangles) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 0, 3}, {0, 1, 3}};  // collinear, repeated index, fine
  MeshStats s = analyse(m);
  EXPECT_EQ(s.degenerateTriangles, 2u);
}

TEST(MeshCheck, OutOfRangeIndexThrows) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 3}};
  EXPECT_THROW(analyse(m), Error);
  EXPECT_THROW(weld(m), Error);
}

TEST(MeshCheck, WeldTriangleSoupOfCube) {
  TriMesh box = test::boxMesh({0, 0, 0}, {1, 1, 1});
  TriMesh soup;
  for (auto t : box.triangles) {
    auto base = int32_t(soup.vertices.size());
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(box.vertices[size_t(t[size_t(k)])]);
    soup.triangles.push_back({base, base + 1, base + 2});
  }
  soup.vertices.push_back({7, 7, 7});  // unreferenced: dropped
  EXPECT_EQ(analyse(soup).boundaryEdges, 36u);
  TriMesh w = weld(soup);
  EXPECT_EQ(w.vertexCount(), 8u);
  EXPECT_EQ(w.triangleCount(), 12u);
  MeshStats s = analyse(w);
  EXPECT_TRUE(s.watertight());
  EXPECT_TRUE(s.oriented());
  EXPECT_EQ(s.genus, 0);
  EXPECT_DOUBLE_EQ(s.volume, 1.0);
  // Welding an already welded mesh changes nothing but possibly the vertex order; twice is idempotent.
  TriMesh w2 = weld(w);
  EXPECT_EQ(w2.vertices, w.vertices);
  EXPECT_EQ(w2.triangles, w.triangles);
}

TEST(MeshCheck, WeldIsExact) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1e-300, 0, 0}, {-0.0, 0, 0}};
  m.triangles = {{0, 1, 2}, {3, 1, 2}, {4, 1, 2}};
  TriMesh w = weld(m);
  EXPECT_EQ(w.vertexCount(), 4u);  // 1e-300 is a different position; -0.0 == 0.0
  EXPECT_EQ(w.triangles[2], w.triangles[0]);
}

}  // namespace
}  // namespace lm
