// OpenVDB .vdb export and import, so grids open in Houdini, Blender and ParaView.
// Exported grids are openvdb::FloatGrid level sets (class GRID_LEVEL_SET, name "sdf" by default) with a
// linear transform of voxel size h whose index (0,0,0) sits at the SdfGrid origin; tiles become
// inactive background (+/- background, sign-correct). Import accepts any level-set FloatGrid.
#pragma once
#include <string>

#include "levelmorph/sdf_grid.h"

namespace lm {

void writeVdb(const std::string& path, const SdfGrid& grid, const std::string& gridName = "sdf");
// Reads the first FloatGrid (or the one named gridName). Throws lm::Error on missing file, no float grid,
// non-uniform voxels.
SdfGrid readVdb(const std::string& path, const std::string& gridName = "");

}  // namespace lm
