// Rasterisation: solids (triangle meshes, analytic primitives, CSG) to a narrow-band SdfGrid.
#pragma once
#include "levelmorph/progress.h"
#include "levelmorph/sdf_grid.h"
#include "levelmorph/solid.h"
#include "levelmorph/trimesh.h"

namespace lm {

// How to choose the lattice: an explicit voxel size wins; otherwise `resolution` voxels across the
// largest extent of the box to cover (the seed's default, 100).
struct LatticeOptions {
  double voxel = 0;                    // world units; 0 = derive from resolution
  int resolution = kDefaultResolution; // voxels across the bounding box
  float bandwidth = kDefaultBandwidth; // narrow-band half-width, voxels
};

// An empty grid (all Outside tiles) whose lattice covers `box` as the options say.
SdfGrid makeLattice(const BBox& box, const LatticeOptions& opt);

// Mesh to SDF on the lattice of `lattice` (its values are replaced).
// Distance: exact Euclidean distance to the nearest triangle for every sample in the band.
// Sign: robust on real-world meshes (holes, duplicates, degenerate or flipped triangles, overlapping
// shells); see docs/ALGORITHMS.md. Open surfaces are closed by the generalised winding number (a point
// is inside where w >= 1/2).
void rasteriseMesh(const TriMesh& mesh, SdfGrid& lattice, const ProgressFn& progress = {});
// Any solid; Mesh leaves are rasterised with rasteriseMesh and combined on the grid.
void rasteriseSolid(const Solid& solid, SdfGrid& lattice, const ProgressFn& progress = {});

// --- CSG on grids (csgUnion / csgIntersect / csgSubtract) ---
// Combines two grids on the same lattice (origin, voxel size, block dims and bandwidth must match, else
// lm::Error) sample-wise into `a`: union a = min(a, b), intersection max(a, b), difference max(a, -b).
// Tiles take part with their value +-background, so the leaves of the result are the union of both leaf
// sets; the result is compacted. Clamping to the band and float rounding commute with min and max, so
// combining two rasterised operands gives exactly the raster of their analytic combination.
enum class GridCsg { Union, Intersect, Subtract };
void combine(SdfGrid& a, const SdfGrid& b, GridCsg op);
inline void csgUnion(SdfGrid& a, const SdfGrid& b) { combine(a, b, GridCsg::Union); }
inline void csgIntersect(SdfGrid& a, const SdfGrid& b) { combine(a, b, GridCsg::Intersect); }
inline void csgSubtract(SdfGrid& a, const SdfGrid& b) { combine(a, b, GridCsg::Subtract); }

// Convenience: lattice from the solid's bounds, then rasterise.
SdfGrid rasterise(const TriMesh& mesh, const LatticeOptions& opt = {}, const ProgressFn& progress = {});
SdfGrid rasterise(const Solid& solid, const LatticeOptions& opt = {}, const ProgressFn& progress = {});

}  // namespace lm
