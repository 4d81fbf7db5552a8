// Rasterisation: solids (triangle meshes, analytic primitives, CSG) to a narrow-band SdfGrid.
#pragma once
#include <optional>

#include "levelmorph/progress.h"
#include "levelmorph/sdf_grid.h"
#include "levelmorph/solid.h"
#include "levelmorph/trimesh.h"

namespace lm {

/// @brief How to choose the lattice: an explicit voxel size wins; otherwise `resolution` voxels across the
/// largest extent of the box to cover (the seed's default, 100).
struct LatticeOptions {
  double voxel = 0;                     // world units; 0 = derive from resolution
  int resolution = kDefaultResolution;  // voxels across the bounding box
  float bandwidth = kDefaultBandwidth;  // narrow-band half-width, voxels
  // Unset: the lattice is centred on the box, so a shape moved by any amount is sampled exactly as before,
  // only moved (rasterisation is translation invariant). Set: the lattice holds this world point as a
  // sample (origin = anchor + h k), so a shape moved by a fraction of a voxel is sampled anew; the
  // repeatability study of the drag case (docs/FLOW.md, "Repeatability") needs that.
  std::optional<Vec3> anchor{};
  // Bytes the grid may need at most; 0: 80% of physical memory. A front end that runs work it did not
  // write (the Lua sandbox's RunOptions::memoryLimit, the fuzzer) sets a lower ceiling.
  double memoryLimit = 0;
};

/// @brief An empty grid (all Outside tiles) whose lattice covers `box` as the options say.
/// @param box  the world box to cover
/// @param opt  voxel size or resolution, and bandwidth
/// @throw lm::Error (naming "voxel", "band" or "resolution") when the voxel size is negative or not
/// finite, the bandwidth is below 1 or not finite, the voxel is finer than 1e-6 of the box's largest
/// coordinate, or the grid would need more than opt.memoryLimit (or 80% of physical memory); and as
/// SdfGrid::voxelSizeFor() and SdfGrid::covering() do
SdfGrid makeLattice(const BBox& box, const LatticeOptions& opt);

/// @brief Mesh to SDF on the lattice of `lattice` (its values are replaced).
/// Distance: exact Euclidean distance to the nearest triangle for every sample in the band.
/// Sign: robust on real-world meshes (holes, duplicates, degenerate or flipped triangles, overlapping
/// shells); see docs/ALGORITHMS.md. Open surfaces are closed by the generalised winding number (a point
/// is inside where w >= 1/2).
/// @param mesh      the surface
/// @param lattice   the grid to fill
/// @param progress  called with stage "rasterise" and the fraction done
/// @throw lm::Error when the mesh has no triangles, a NaN or infinite vertex, a vertex index out of
/// range, or only degenerate (zero-area) triangles
void rasteriseMesh(const TriMesh& mesh, SdfGrid& lattice, const ProgressFn& progress = {});
/// @brief Any solid to SDF on the lattice of `lattice` (its values are replaced); Mesh leaves are
/// rasterised with rasteriseMesh and combined on the grid.
/// @param solid     the solid
/// @param lattice   the grid to fill
/// @param progress  called with the fraction done
/// @throw lm::Error as rasteriseMesh() does for a Mesh leaf
void rasteriseSolid(const Solid& solid, SdfGrid& lattice, const ProgressFn& progress = {});

// --- CSG on grids (csgUnion / csgIntersect / csgSubtract) ---
/// @brief Combines two grids on the same lattice sample-wise into `a`: union a = min(a, b), intersection
/// max(a, b), difference max(a, -b).
/// Tiles take part with their value +-background, so the leaves of the result are the union of both leaf
/// sets; the result is compacted. Clamping to the band and float rounding commute with min and max, so
/// combining two rasterised operands gives exactly the raster of their analytic combination.
enum class GridCsg { Union, Intersect, Subtract };
/// @param a   the first operand and the result
/// @param b   the second operand
/// @param op  which combination
/// @throw lm::Error when the two grids' origin, voxel size, block dims or bandwidth differ
void combine(SdfGrid& a, const SdfGrid& b, GridCsg op);
inline void csgUnion(SdfGrid& a, const SdfGrid& b) { combine(a, b, GridCsg::Union); }
inline void csgIntersect(SdfGrid& a, const SdfGrid& b) { combine(a, b, GridCsg::Intersect); }
inline void csgSubtract(SdfGrid& a, const SdfGrid& b) { combine(a, b, GridCsg::Subtract); }

/// @brief Convenience: makeLattice() from the shape's bounds, then rasteriseMesh() / rasteriseSolid().
/// @throw lm::Error when the mesh has no triangles or only degenerate ones, and as makeLattice() and
/// rasteriseMesh() / rasteriseSolid() do
SdfGrid rasterise(const TriMesh& mesh, const LatticeOptions& opt = {}, const ProgressFn& progress = {});
SdfGrid rasterise(const Solid& solid, const LatticeOptions& opt = {}, const ProgressFn& progress = {});

}  // namespace lm
