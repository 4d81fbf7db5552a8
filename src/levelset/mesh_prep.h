// Clean-up of a triangle soup before rasterisation: what makes inside/outside robust on real files.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "levelmorph/trimesh.h"

namespace lm::detail {

struct PreparedMesh {
  TriMesh mesh;              // welded; no degenerate or duplicate triangles; shells consistently oriented
  size_t boundaryEdges = 0;  // edges used once (holes, open surfaces)
  size_t nonManifoldEdges = 0;
  size_t droppedDegenerate = 0, droppedDuplicate = 0, flipped = 0;
  bool closed() const { return boundaryEdges == 0 && nonManifoldEdges == 0; }
};

// Validates (finite coordinates, indices in range, at least one triangle; throws lm::Error with `name`),
// welds identical positions, drops zero-area and duplicate triangles, and makes every edge-connected shell
// consistently oriented. Each shell keeps the orientation that most of its area already had, so a
// deliberately inverted inner shell (a cavity) stays a cavity while stray flipped triangles are mended.
PreparedMesh prepareMesh(const TriMesh& in, const std::string& name);

}  // namespace lm::detail
