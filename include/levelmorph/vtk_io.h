// VTK XML output for ParaView: surfaces as PolyData (.vtp), fields as ImageData (.vti), and .vti read back.
#pragma once
#include <string>

#include "levelmorph/sdf_grid.h"
#include "levelmorph/trimesh.h"

namespace lm {

// Triangle surface as .vtp (binary-appended, raw, little endian).
void writeVtp(const std::string& path, const TriMesh& mesh);
// The field as .vti over the grid's whole index domain: point data "sdf" (float, world units,
// negative inside) and cell data "occupancy" (0 vacant, 1 occupied, 2 cut).
void writeVti(const std::string& path, const SdfGrid& grid);
// Reads a .vti that writeVti wrote back into the same grid (samples, tiles, lattice; the band is the
// largest |sdf|, which writeVti stores at every tile). Other ImageData files (compressed, encoded,
// other types or extents) are refused with lm::Error(path, ...) saying so.
SdfGrid readVti(const std::string& path);

}  // namespace lm
