// Inside/outside of lattice samples for a triangle mesh.
//
// Scanline winding numbers: every lattice line parallel to an axis is intersected with all triangles
// once; the winding number of a sample is the signed count of crossings before it on its line. Shared
// edges and vertices are resolved by symbolic perturbation of the line (simulation of simplicity on the
// edge functions, evaluated in a canonical vertex order), so a line through a closed mesh sees exactly
// one crossing where it passes through an edge or a vertex. A line whose crossings do not sum to zero
// has passed through a hole: its votes are not used. Samples no valid line can decide fall back to the
// generalised winding number (Jacobson et al., SIGGRAPH 2013), summed exactly over all triangles.
#pragma once
#if defined(__linux__)
#endif

#include <cstddef>
#include <cstdint>
#include <vector>

#include "levelmorph/sdf_grid.h"
#include "levelmorph/trimesh.h"

namespace lm::detail {

// A vector of n value-initialised elements whose storage got adviseHugePages (sdf_grid.h) first.
template <class T>
std::vector<T> prefaultedVector(size_t n, const T& value = T()) {
  std::vector<T> v;
  v.reserve(n);
  adviseHugePages(v.data(), n * sizeof(T));
  v.resize(n, value);
  return v;
}

class ScanlineWinding {
 public:
  // `indexMesh`: vertices already in the lattice's index space (world -> (p - origin) / h).
  ScanlineWinding(const TriMesh& indexMesh, const Coord& dims, int axis);
  // Winding number at sample ijk along this axis; *valid is false when the line is broken by a hole.
  int windingAt(const Coord& ijk, bool* valid) const;
  // Winding numbers at `count` samples of one line: ijk with ijk[axis] replaced by pos[0..count), which
  // must be ascending. One sweep over the line's crossings; the same values as windingAt.
  void windingAlong(const Coord& ijk, const int32_t* pos, int count, int* w, bool* valid) const;
  int axis() const { return axis_; }
  size_t invalidLines() const { return invalidLines_; }

 private:
  int axis_, u_, v_;
  Coord dims_;
  std::vector<int64_t> offset_;  // [lines + 1] start of each line's crossings
  std::vector<float> pos_;       // crossing position along the axis, sorted within a line
  std::vector<int8_t> delta_;    // +1 entering, -1 leaving
  std::vector<uint8_t> valid_;   // [lines]
  size_t invalidLines_ = 0;
};

// Generalised winding number of point p (index space), exact sum of solid angles.
double generalisedWinding(const TriMesh& indexMesh, const Vec3& p);

}  // namespace lm::detail
