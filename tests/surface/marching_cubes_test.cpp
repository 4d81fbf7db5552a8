// Marching cubes: topology (watertight, manifold, oriented, genus), accuracy on analytic shapes,
// ambiguity stress on random fields, tiles and domain boundaries, determinism across thread counts.
#include "levelmorph/marching_cubes.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "../../src/surface/mc_table.h"
#include "analytic_grid.h"
#include "levelmorph/error.h"
#include "levelmorph/mesh_check.h"

namespace lm {
namespace {

using test::analyticGrid;
constexpr double kPi = std::numbers::pi;

void expectClosedOriented(const MeshStats& s) {
  EXPECT_GT(s.triangles, 0u);
  EXPECT_EQ(s.boundaryEdges, 0u);
  EXPECT_EQ(s.nonManifoldEdges, 0u);
  EXPECT_EQ(s.inconsistentEdges, 0u);
  EXPECT_TRUE(s.watertight());
  EXPECT_TRUE(s.oriented());
}

// Every vertex must be used by some triangle (one vertex per crossed edge, none spare).
void expectAllVerticesUsed(const TriMesh& m) {
  std::vector<char> used(m.vertexCount(), 0);
  for (const auto& t : m.triangles)
    for (int32_t v : t) used[size_t(v)] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), char(0)), 0);
}

// Number of lattice edges (including those to the +background samples just outside the domain) whose
// end samples differ in inside-ness: exactly the vertex count marching cubes must produce when every
// block is a leaf or next to one.
size_t crossedEdges(const SdfGrid& g, float iso) {
  Coord d = g.voxelDims();
  size_t n = 0;
  for (int k = -1; k <= d.k; ++k)
    for (int j = -1; j <= d.j; ++j)
      for (int i = -1; i <= d.i; ++i) {
        bool a = g.value({i, j, k}) < iso;
        n += a != (g.value({i + 1, j, k}) < iso);
        n += a != (g.value({i, j + 1, k}) < iso);
        n += a != (g.value({i, j, k + 1}) < iso);
      }
  return n;
}

// ---- the case table itself ----

TEST(MarchingCubesTable, EveryCaseIsTriangulatedWithoutFallback) {
  const auto& t = mc::Table::get();
  EXPECT_EQ(t.fallbacks(), 0);
  for (int config = 0; config < 256; ++config) {
    const int amb = t.ambiguousFaces(config);
    for (int bits = amb;; bits = (bits - 1) & amb) {
      const mc::Case& c = t.lookup(config, bits);
      auto inside = [&](int corner) { return (config >> corner) & 1; };
      // Each crossed edge is used, no other; directed edges inside the cell appear once each way, and
      // the cell's open boundary consists of segments between crossings on a common face.
      int useCount[12] = {};
      int directed[12][12] = {};
      for (int k = 0; k < c.triangles * 3; ++k) {
        int e = c.edge[k], f = c.edge[(k / 3) * 3 + (k + 1) % 3];
        ++useCount[e];
        ++directed[e][f];
      }
      for (int e = 0; e < 12; ++e) {
        const bool crossed = inside(mc::edgeCorner0(e)) != inside(mc::edgeCorner1(e));
        EXPECT_EQ(crossed, useCount[e] > 0) << "config " << config << " edge " << e;
      }
      for (int a = 0; a < 12; ++a)
        for (int b = 0; b < 12; ++b) {
          EXPECT_LE(directed[a][b], 1) << "config " << config << " bits " << bits;
          if (directed[a][b] && !directed[b][a]) {
            EXPECT_NE(mc::edgeFaces(a) & mc::edgeFaces(b), 0) << "config " << config << " open edge " << a << "-" << b;
          }
        }
      if (bits == 0) break;
    }
  }
  // One inside corner (corner 0 at the origin): the triangle's normal must point away from it.
  const mc::Case& one = t.lookup(1, 0);
  ASSERT_EQ(one.triangles, 1);
  EXPECT_EQ(one.edge[0], 0);  // x edge, then y edge, then z edge: (t,0,0),(0,t,0),(0,0,t) -> normal (1,1,1)
  EXPECT_EQ(one.edge[1], 4);
  EXPECT_EQ(one.edge[2], 8);
}

// Exhaustive compatibility across a shared face, for every pair of cases that can meet there (same signs
// on the face, same resolution bit if it is ambiguous): the contour segments on the face must be the
// same, traversed in opposite directions (no crack, consistent orientation), and no edge between two
// crossings of the face may be drawn by both cells (it would be used four times). This covers cases the
// random fields below happen not to produce.
TEST(MarchingCubesTable, NeighbouringCasesAgreeOnEveryFace) {
  const auto& t = mc::Table::get();
  struct Info {
    int config, bits;
    bool directed[12][12];
  };
  std::vector<Info> cases;
  for (int config = 1; config < 255; ++config) {
    const int amb = t.ambiguousFaces(config);
    for (int bits = amb;; bits = (bits - 1) & amb) {
      Info in{config, bits, {}};
      const mc::Case& c = t.lookup(config, bits);
      for (int k = 0; k < c.triangles * 3; ++k) in.directed[c.edge[k]][c.edge[(k / 3) * 3 + (k + 1) % 3]] = true;
      cases.push_back(in);
      if (bits == 0) break;
    }
  }
  int pairs = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const int fa = 2 * axis + 1, fb = 2 * axis;  // the shared face is A's high face and B's low face
    auto faceSigns = [&](int config, int f) {
      int m = 0;
      for (int q = 0; q < 4; ++q) m |= ((config >> mc::faceCorner(f, q)) & 1) << q;
      return m;
    };
    // Edge of A on face fa -> the same lattice edge seen from B.
    auto toB = [&](int e) { return mc::edgeOf(mc::edgeAxis(e), mc::edgeCorner0(e) & ~(1 << axis)); };
    for (const Info& A : cases)
      for (const Info& B : cases) {
        if (faceSigns(A.config, fa) != faceSigns(B.config, fb)) continue;
        if (((A.bits >> fa) & 1) != ((B.bits >> fb) & 1)) continue;
        ++pairs;
        for (int a = 0; a < 12; ++a)
          for (int b = 0; b < 12; ++b) {
            const int common = mc::edgeFaces(a) & mc::edgeFaces(b);
            if (a == b || !((common >> fa) & 1)) continue;
            const int ea = toB(a), eb = toB(b);
            const bool openA = A.directed[a][b] && !A.directed[b][a];
            const bool openB = B.directed[eb][ea] && !B.directed[ea][eb];
            ASSERT_EQ(openA, openB) << "configs " << A.config << "/" << B.config << " axis " << axis;
            const bool diagA = A.directed[a][b] && A.directed[b][a];
            const bool diagB = B.directed[ea][eb] && B.directed[eb][ea];
            ASSERT_FALSE(diagA && diagB) << "configs " << A.config << "/" << B.config << " axis " << axis;
          }
      }
  }
  EXPECT_GT(pairs, 10000);
}

// ---- analytic shapes ----

TEST(MarchingCubes, SphereAtResolution100) {
  const double r = 0.5, h = 0.01;
  const Vec3 c{0.013, -0.007, 0.021};  // off-lattice centre: no symmetric special cases
  SdfGrid g = analyticGrid(BBox{c - Vec3{r, r, r}, c + Vec3{r, r, r}}, h,
                           [&](const Vec3& p) { return test::sphereDist(p, c, r); });
  TriMesh m = extractSurface(g);
  MeshStats s = analyse(m);
  expectClosedOriented(s);
  expectAllVerticesUsed(m);
  EXPECT_EQ(s.shells, 1u);
  EXPECT_EQ(s.genus, 0);
  const double v0 = 4.0 / 3.0 * kPi * r * r * r, a0 = 4 * kPi * r * r;
  const double dv = (s.volume - v0) / v0, da = (s.area - a0) / a0;
  std::printf("sphere N=100: %zu vertices, %zu triangles, volume error %+.4f%%, area error %+.4f%%\n", s.vertices,
              s.triangles, 100 * dv, 100 * da);
  // The acceptance: volume within 0.5%, area within 1% (an inscribed polyhedron at h = r/50 is
  // low by O((h/r)^2), well inside these bounds).
  EXPECT_LT(std::fabs(dv), 0.005);
  EXPECT_LT(std::fabs(da), 0.01);
  // Vertices interpolate an exact distance linearly along edges of length h: off the sphere by at most
  // ~h^2 / (2r) = 1e-4 (chord sagitta), usually far less.
  double worst = 0;
  for (const auto& v : m.vertices) worst = std::max(worst, std::fabs(length(v - c) - r));
  EXPECT_LT(worst, h * h / (2 * r));
}

TEST(MarchingCubes, TorusHasGenusOne) {
  const double R = 0.35, r = 0.12, h = 0.01;
  SdfGrid g = analyticGrid(BBox{{-R - r, -R - r, -r}, {R + r, R + r, r}}, h,
                           [&](const Vec3& p) { return test::torusDist(p, R, r); });
  MeshStats s = analyse(extractSurface(g));
  expectClosedOriented(s);
  EXPECT_EQ(s.shells, 1u);
  EXPECT_EQ(s.genus, 1);
  // Volume 2 pi^2 R r^2; r = 12 h is coarser than the sphere, so allow 1%.
  const double v0 = 2 * kPi * kPi * R * r * r;
  EXPECT_NEAR(s.volume, v0, 0.01 * v0);
}

void checkCube(const Vec3& axis, double angle) {
  const double half = 0.4, h = 0.01;
  auto dist = [&](const Vec3& p) { return test::boxDist(test::rotate(p, axis, -angle), Vec3{half, half, half}); };
  const double ext = half * std::sqrt(3.0);
  SdfGrid g = analyticGrid(BBox{{-ext, -ext, -ext}, {ext, ext, ext}}, h, dist);
  TriMesh m = extractSurface(g);
  MeshStats s = analyse(m);
  expectClosedOriented(s);
  expectAllVerticesUsed(m);
  EXPECT_EQ(s.shells, 1u);
  EXPECT_EQ(s.genus, 0);
  // Only the edges and corners are cut off (by O(h^2) per unit edge length): within 0.5% of 0.512.
  const double v0 = std::pow(2 * half, 3);
  EXPECT_NEAR(s.volume, v0, 0.005 * v0) << "angle " << angle;
}

TEST(MarchingCubes, AxisAlignedCube) { checkCube({1, 0, 0}, 0.0); }
TEST(MarchingCubes, RotatedCubes) {
  checkCube(normalize(Vec3{1, 2, 3}), 0.5);
  checkCube(normalize(Vec3{0, 0, 1}), kPi / 4);
  checkCube(normalize(Vec3{1, 1, 1}), 1.1);
}

TEST(MarchingCubes, NonZeroIso) {
  const double r = 0.3, h = 0.01;
  const float iso = 0.015f;
  SdfGrid g = analyticGrid(BBox{{-r, -r, -r}, {r, r, r}}, h, [&](const Vec3& p) { return length(p) - r; });
  MeshStats s = analyse(extractSurface(g, iso));
  expectClosedOriented(s);
  const double re = r + iso, v0 = 4.0 / 3.0 * kPi * re * re * re;
  EXPECT_NEAR(s.volume, v0, 0.005 * v0);  // same accuracy argument as the sphere test
  EXPECT_THROW(extractSurface(g, g.background()), Error);
  EXPECT_THROW(extractSurface(g, -2 * g.background()), Error);
}

TEST(MarchingCubes, EmptyGridGivesEmptyMesh) {
  EXPECT_TRUE(extractSurface(SdfGrid{}).empty());
  SdfGrid g({0, 0, 0}, 1.0, {2, 2, 2});
  EXPECT_TRUE(extractSurface(g).empty());
  for (int n = 0; n < 8; ++n) g.setTile({n & 1, (n >> 1) & 1, n >> 2}, true);
  // All Inside tiles, no leaf: still closed, by the +background samples just outside the domain.
  MeshStats s = analyse(extractSurface(g));
  expectClosedOriented(s);
  EXPECT_EQ(s.genus, 0);
}

// Inside tiles touching Outside tiles directly (no leaf between: not a proper narrow band, but possible
// in a hand-made or imported grid) still give a closed surface, half-way between the samples.
TEST(MarchingCubes, TilesOfBothSignsWithoutLeaves) {
  SdfGrid g({0, 0, 0}, 1.0, {4, 4, 4});
  g.setTile({1, 1, 1}, true);
  g.setTile({2, 1, 1}, true);
  g.setTile({2, 2, 2}, true);  // touches the others along an edge only
  TriMesh m = extractSurface(g);
  MeshStats s = analyse(m);
  expectClosedOriented(s);
  EXPECT_EQ(s.vertices, crossedEdges(g, 0.0f));
  EXPECT_EQ(s.eulerCharacteristic % 2, 0);
  // Three 8^3-sample blocks: each surface sits half a voxel outside the samples (t = 1/2), so the solid
  // is three 8^3 voxel cubes less the chamfers of marching cubes along edges and corners.
  EXPECT_GT(s.volume, 3 * 7.0 * 7.0 * 7.0);
  EXPECT_LT(s.volume, 3 * 8.0 * 8.0 * 8.0);
}

// Two spheres a fraction of a voxel apart: saddle-shaped, ambiguous faces along the gap.
TEST(MarchingCubes, NearlyTouchingSpheres) {
  const double r = 0.25, h = 0.01;
  for (double gap : {0.05 * h, 0.3 * h, 0.7 * h, 1.3 * h}) {
    const Vec3 c1{-(r + gap / 2), 0.0021, -0.0013}, c2{r + gap / 2, 0.0021, -0.0013};
    auto dist = [&](const Vec3& p) { return std::min(test::sphereDist(p, c1, r), test::sphereDist(p, c2, r)); };
    SdfGrid g = analyticGrid(BBox{{-2 * r - gap, -r, -r}, {2 * r + gap, r, r}}, h, dist);
    TriMesh m = extractSurface(g);
    MeshStats s = analyse(m);
    expectClosedOriented(s);
    expectAllVerticesUsed(m);
    EXPECT_EQ(s.eulerCharacteristic % 2, 0);  // closed orientable surfaces
    // Bridges across the gap are at most a voxel in size: volume within 1% of two spheres.
    const double v0 = 2 * 4.0 / 3.0 * kPi * r * r * r;
    EXPECT_NEAR(s.volume, v0, 0.01 * v0) << "gap " << gap;
  }
}

// ---- random fields: the crack detector ----

enum class Field { Uniform, Quantised, Binary };

// blocks^3 grid; every block a leaf except optionally the central 2^3 blocks as Inside tiles.
SdfGrid randomGrid(int blocks, unsigned seed, Field field, bool insideCore) {
  SdfGrid g({0.5, -1.25, 3.0}, 0.5, {blocks, blocks, blocks});
  const float bg = g.background();
  std::vector<int64_t> leaves;
  for (int64_t n = 0; n < int64_t(g.blockCount()); ++n) {
    Coord b = g.blockCoord(n);
    const int lo = blocks / 2 - 1, hi = blocks / 2;
    const bool core = insideCore && b.i >= lo && b.i <= hi && b.j >= lo && b.j <= hi && b.k >= lo && b.k <= hi;
    if (core) {
      g.setTile(b, true);
    } else {
      leaves.push_back(n);
    }
  }
  g.setLeaves(leaves);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uni(-bg, bg);
  std::uniform_int_distribution<int> q(-2, 2);
  for (size_t s = 0; s < g.leafCount(); ++s)
    for (float& v : g.leaf(int32_t(s)).v) {
      switch (field) {
        case Field::Uniform:
          v = uni(rng);
          break;
        case Field::Quantised:
          v = float(q(rng)) * bg / 2;
          break;  // many samples exactly at iso 0
        case Field::Binary:
          v = (rng() & 1) ? bg : -bg;
          break;  // maximal ambiguity, all faces saddles
      }
    }
  return g;
}

TEST(MarchingCubes, RandomFieldsAreAlwaysWatertight) {
  int cases = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const Field field = Field(seed % 3);
    const bool core = (seed % 4) == 0;
    const int blocks = core ? 4 : 2;  // 16^3 leaf samples, or 32^3 around an Inside-tile core
    SdfGrid g = randomGrid(blocks, seed, field, core);
    const float iso = (seed % 5 == 0) ? 0.37f * g.background() : 0.0f;
    TriMesh m = extractSurface(g, iso);
    MeshStats s = analyse(m);
    SCOPED_TRACE("seed " + std::to_string(seed));
    expectClosedOriented(s);
    expectAllVerticesUsed(m);
    EXPECT_EQ(s.vertices, crossedEdges(g, iso));
    EXPECT_EQ(s.eulerCharacteristic % 2, 0);
    EXPECT_GT(s.volume, 0.0);  // outward: the signed volume is the (positive) inside volume
    ++cases;
  }
  EXPECT_EQ(cases, 40);
}

// Leaves next to tiles of both signs and to the domain boundary, with the surface crossing block faces.
TEST(MarchingCubes, LeafTileAndDomainBoundaries) {
  // A plane-like field in a 3x3x3-block domain: leaves in the middle layer of blocks only, Inside tiles
  // below, Outside above; the surface is a plane that runs into the domain boundary on four sides, where
  // the outside-the-domain samples (+background) close it.
  SdfGrid g({0, 0, 0}, 1.0, {3, 3, 3});
  const float bg = g.background();
  std::vector<int64_t> leaves;
  for (int64_t n = 0; n < int64_t(g.blockCount()); ++n) {
    Coord b = g.blockCoord(n);
    if (b.k == 1)
      leaves.push_back(n);
    else if (b.k == 0)
      g.setTile(b, true);
  }
  g.setLeaves(leaves);
  for (size_t s = 0; s < g.leafCount(); ++s) {
    Coord b = g.leafBlock(int32_t(s));
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x) {
          double gz = b.k * kBlockDim + z, gx = b.i * kBlockDim + x;
          g.leaf(int32_t(s)).v[localIndex(x, y, z)] = float(std::clamp(gz - 11.3 + 0.05 * gx, -double(bg), double(bg)));
        }
  }
  TriMesh m = extractSurface(g);
  MeshStats s = analyse(m);
  expectClosedOriented(s);
  EXPECT_EQ(s.shells, 1u);
  EXPECT_EQ(s.genus, 0);
  EXPECT_EQ(s.vertices, crossedEdges(g, 0.0f));
  // Inside region: the slab below the plane, clipped to the domain [0, 23]^3 (cells reaching to the
  // samples just outside it add up to half a voxel all round). Sanity bound only.
  EXPECT_GT(s.volume, 23.0 * 23.0 * 10.0);
  EXPECT_LT(s.volume, 25.0 * 25.0 * 13.0);
}

// NaN samples (a corrupt grid) count as outside (NaN < iso is false): the mesh stays closed and every
// vertex finite (an edge towards a NaN sample gets its midpoint).
TEST(MarchingCubes, NaNSamplesCountAsOutside) {
  SdfGrid g = randomGrid(2, 99, Field::Uniform, false);
  for (int n = 0; n < 200; ++n) g.leaf(int32_t(n % g.leafCount())).v[(n * 37) % kBlockVoxels] = std::nanf("");
  TriMesh m = extractSurface(g);
  MeshStats s = analyse(m);
  expectClosedOriented(s);
  for (const auto& v : m.vertices) ASSERT_TRUE(isFinite(v));
}

// ---- determinism ----

TEST(MarchingCubes, IdenticalOutputForAnyThreadCount) {
  const double h = 0.008;
  auto dist = [](const Vec3& p) {
    return std::min(test::sphereDist(p, {0.1, 0, 0}, 0.3), test::torusDist(p - Vec3{-0.1, 0.05, 0}, 0.3, 0.08));
  };
  SdfGrid g = analyticGrid(BBox{{-0.4, -0.4, -0.4}, {0.45, 0.4, 0.4}}, h, dist);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  TriMesh a = extractSurface(g);
  omp_set_num_threads(4);
  TriMesh b = extractSurface(g);
  omp_set_num_threads(3);
  TriMesh c = extractSurface(g);
  omp_set_num_threads(saved);
  ASSERT_GT(a.triangleCount(), 1000u);
  // Exact equality (bitwise for the doubles): the output is independent of scheduling.
  EXPECT_TRUE(a.vertices == b.vertices);
  EXPECT_TRUE(a.triangles == b.triangles);
  EXPECT_TRUE(a.vertices == c.vertices);
  EXPECT_TRUE(a.triangles == c.triangles);
  expectClosedOriented(analyse(a));
}

// A morph reuses one mesh's storage frame after frame: larger, smaller and empty grids in turn must give
// exactly what a fresh extraction gives, and the reused analysis buffers the same statistics.
TEST(MarchingCubes, ReusedMeshAndBuffersGiveFreshResults) {
  const double h = 0.01;
  std::vector<SdfGrid> grids;
  grids.push_back(analyticGrid(BBox{{-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}}, h, [](const Vec3& p) {
    return test::sphereDist(p, {0.01, 0, 0}, 0.45);
  }));
  grids.push_back(analyticGrid(BBox{{-0.5, -0.5, -0.2}, {0.5, 0.5, 0.2}}, h,
                               [](const Vec3& p) { return test::torusDist(p, 0.3, 0.1); }));
  grids.push_back(SdfGrid{});
  grids.push_back(analyticGrid(BBox{{-0.2, -0.2, -0.2}, {0.2, 0.2, 0.2}}, h, [](const Vec3& p) {
    return test::sphereDist(p, {0, 0, 0}, 0.1);
  }));
  grids.push_back(grids[0]);
  TriMesh reused;
  AnalyseBuffers buffers;
  for (size_t n = 0; n < grids.size(); ++n) {
    SCOPED_TRACE(n);
    const TriMesh fresh = extractSurface(grids[n]);
    extractSurface(grids[n], reused);
    EXPECT_TRUE(reused.vertices == fresh.vertices);
    EXPECT_TRUE(reused.triangles == fresh.triangles);
    const MeshStats a = analyse(fresh), b = analyse(reused, buffers);
    EXPECT_EQ(a.volume, b.volume);
    EXPECT_EQ(a.area, b.area);
    EXPECT_EQ(a.boundaryEdges, b.boundaryEdges);
    EXPECT_EQ(a.shells, b.shells);
    EXPECT_EQ(a.eulerCharacteristic, b.eulerCharacteristic);
    EXPECT_EQ(a.genus, b.genus);
  }
  EXPECT_EQ(analyse(extractSurface(grids[1]), buffers).genus, 1);
}

}  // namespace
}  // namespace lm
