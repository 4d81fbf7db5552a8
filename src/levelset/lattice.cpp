#include <cmath>

#include "levelmorph/error.h"
#include "levelmorph/rasterise.h"

namespace lm {

SdfGrid makeLattice(const BBox& box, const LatticeOptions& opt) {
  // NaN compares false both ways, so `voxel < 0` let it through as "derive from the resolution".
  if (!(opt.voxel >= 0) || !std::isfinite(opt.voxel))
    throw Error("voxel", "voxel size must be a positive finite number (0 derives it from the resolution)");
  if (!(opt.bandwidth >= 1) || !std::isfinite(opt.bandwidth))
    throw Error("band", "narrow-band half-width must be a finite number of at least 1 voxel");
  const double h = opt.voxel > 0 ? opt.voxel : SdfGrid::voxelSizeFor(box, opt.resolution);
  // Refuse before allocating: the band of a surface that fills the box holds at most about the box's
  // surface area (in voxels) times the band's thickness, rounded up to whole blocks; plus the block table.
  const Vec3 s = box.size() / h + Vec3{2 * (opt.bandwidth + 1), 2 * (opt.bandwidth + 1), 2 * (opt.bandwidth + 1)};
  const double area = 2 * (s.x * s.y + s.y * s.z + s.z * s.x);
  const double leafBytes = area * (2 * opt.bandwidth + kBlockDim) * sizeof(float);
  const double tableBytes = s.x * s.y * s.z / kBlockVoxels * sizeof(int32_t);
  requireMemory(leafBytes + tableBytes, opt.voxel > 0 ? "voxel" : "resolution",
                "a grid of voxel size " + std::to_string(h));
  return SdfGrid::covering(box, h, opt.bandwidth);
}

}  // namespace lm
