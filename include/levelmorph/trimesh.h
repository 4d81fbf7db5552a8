// Indexed triangle mesh, the currency of mesh I/O, rasterisation input and surface extraction output.
// Vertices are in world units; triangles are counter-clockwise seen from outside (outward normals).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "levelmorph/vec.h"

namespace lm {

/// @brief An indexed triangle mesh (see the top of this file).
struct TriMesh {
  std::vector<Vec3> vertices;                     // [V] world positions
  std::vector<std::array<int32_t, 3>> triangles;  // [T] vertex indices, CCW from outside

  size_t vertexCount() const { return vertices.size(); }
  size_t triangleCount() const { return triangles.size(); }
  /// @brief True when the mesh has no triangles.
  bool empty() const { return triangles.empty(); }
  /// @brief The box of all vertices (referenced or not).
  BBox bounds() const {
    BBox b;
    for (const auto& v : vertices) b.add(v);
    return b;
  }
  /// @brief False when every triangle has zero area (or no triangle is valid): such a mesh bounds nothing,
  /// and its box may be a point, which rasterisation could only report as "bounding box is empty".
  bool hasArea() const {
    const auto nv = uint64_t(vertices.size());
    for (const auto& t : triangles) {
      if (uint64_t(int64_t(t[0])) >= nv || uint64_t(int64_t(t[1])) >= nv || uint64_t(int64_t(t[2])) >= nv) continue;
      const Vec3 &a = vertices[size_t(t[0])], &b = vertices[size_t(t[1])], &c = vertices[size_t(t[2])];
      if (length(cross(b - a, c - a)) > 0) return true;
    }
    return false;
  }
  /// @brief Appends another mesh (several solids in one file, shells of a CSG), its indices shifted.
  void append(const TriMesh& o) {
    auto base = static_cast<int32_t>(vertices.size());
    vertices.insert(vertices.end(), o.vertices.begin(), o.vertices.end());
    for (auto t : o.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
};

}  // namespace lm
