#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "levelmorph/error.h"
#include "levelmorph/rasterise.h"

namespace lm {

namespace {
std::string formatShort(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}
}  // namespace

SdfGrid makeLattice(const BBox& box, const LatticeOptions& opt) {
  // NaN compares false both ways, so `voxel < 0` let it through as "derive from the resolution".
  if (!(opt.voxel >= 0) || !std::isfinite(opt.voxel))
    throw Error("voxel", "voxel size must be a positive finite number (0 derives it from the resolution)");
  if (!(opt.bandwidth >= 1) || !std::isfinite(opt.bandwidth))
    throw Error("band", "narrow-band half-width must be a finite number of at least 1 voxel");
  const double h = opt.voxel > 0 ? opt.voxel : SdfGrid::voxelSizeFor(box, opt.resolution);
  const char* param = opt.voxel > 0 ? "voxel" : "resolution";  // the field; front ends name their flag
  // Sample positions are origin + h * i in doubles, and surfaces are written as 32-bit floats (STL, VTK),
  // which keep about 7 digits: a voxel finer than 1e-6 of the coordinates is lost in them (a sphere at
  // x = 1e15 came out as OpenVDB's "Inversion of singular 4x4 matrix" when written).
  const double reach = box.empty() ? 0.0
                                   : std::max({std::fabs(box.lo.x), std::fabs(box.lo.y), std::fabs(box.lo.z),
                                               std::fabs(box.hi.x), std::fabs(box.hi.y), std::fabs(box.hi.z)});
  if (!(h > 0) || !std::isfinite(h) || h < 1e-6 * reach)
    throw Error(param, "voxel size " + formatShort(h) + " is too fine for coordinates as large as " +
                           formatShort(reach) +
                           ": a voxel must be at least 1e-6 of them (outputs keep about 7 digits); move the shape "
                           "nearer the origin or use a coarser voxel");
  // Refuse before allocating: the band of a surface that fills the box holds at most about the box's
  // surface area (in voxels) times the band's thickness, rounded up to whole blocks; plus the block table.
  const Vec3 s = box.size() / h + Vec3{2 * (opt.bandwidth + 1), 2 * (opt.bandwidth + 1), 2 * (opt.bandwidth + 1)};
  const double area = 2 * (s.x * s.y + s.y * s.z + s.z * s.x);
  const double leafBytes = area * (2 * opt.bandwidth + kBlockDim) * sizeof(float);
  const double tableBytes = s.x * s.y * s.z / kBlockVoxels * sizeof(int32_t);
  requireMemory(leafBytes + tableBytes, param, "a grid of voxel size " + std::to_string(h), opt.memoryLimit);
  return SdfGrid::covering(box, h, opt.bandwidth, opt.anchor);
}

}  // namespace lm
