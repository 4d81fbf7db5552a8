#include "levelmorph/error.h"
#include "levelmorph/rasterise.h"

namespace lm {

SdfGrid makeLattice(const BBox& box, const LatticeOptions& opt) {
  if (opt.voxel < 0) throw Error("--voxel", "voxel size must be positive");
  const double h = opt.voxel > 0 ? opt.voxel : SdfGrid::voxelSizeFor(box, opt.resolution);
  return SdfGrid::covering(box, h, opt.bandwidth);
}

}  // namespace lm
