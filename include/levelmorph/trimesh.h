// Indexed triangle mesh, the currency of mesh I/O, rasterisation input and surface extraction output.
// Vertices are in world units; triangles are counter-clockwise seen from outside (outward normals).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "levelmorph/vec.h"

namespace lm {

struct TriMesh {
  std::vector<Vec3> vertices;                    // [V] world positions
  std::vector<std::array<int32_t, 3>> triangles;  // [T] vertex indices, CCW from outside

  size_t vertexCount() const { return vertices.size(); }
  size_t triangleCount() const { return triangles.size(); }
  bool empty() const { return triangles.empty(); }
  BBox bounds() const {
    BBox b;
    for (const auto& v : vertices) b.add(v);
    return b;
  }
  // Appends another mesh (several solids in one file, shells of a CSG).
  void append(const TriMesh& o) {
    auto base = static_cast<int32_t>(vertices.size());
    vertices.insert(vertices.end(), o.vertices.begin(), o.vertices.end());
    for (auto t : o.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
};

}  // namespace lm
