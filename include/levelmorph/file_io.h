// Files by extension: the one place that maps a file name to its format, for the command line and both
// scripting layers. The readers and writers themselves are mesh_io.h (STL, OBJ), vtk_io.h (VTP, VTI) and
// vdb_io.h (OpenVDB); this header only dispatches. Extensions are case-insensitive ("Part.STL" is STL).
#pragma once
#include <string>

#include "levelmorph/sdf_grid.h"
#include "levelmorph/solid.h"
#include "levelmorph/trimesh.h"

namespace lm {

// ".stl" for "Part.STL"; empty when the name has no extension.
std::string fileExtension(const std::string& path);

// @brief A solid from a primitive spec ("sphere:r=0.5", solid.h) or a mesh file (.stl, .obj), as the CLI's
// INPUT and the scripting layers' solid() take it. A mesh leaf is named by its path.
// @throw lm::Error naming the input when the spec or the file is bad.
Solid loadSolid(const std::string& input);

// True when `path` names a grid file by its extension (.vdb, .vti), which readGrid reads.
bool isGridFile(const std::string& path);
// @brief A grid from .vdb (OpenVDB level set) or .vti (as writeVti writes it).
// @throw lm::Error(path, ...) for another extension or an unreadable file.
SdfGrid readGrid(const std::string& path);
// @brief Writes .vdb (OpenVDB) or .vti (ParaView ImageData).
// @throw lm::Error(path, ...) for another extension or a failed write.
void writeGrid(const std::string& path, const SdfGrid& grid);
// @brief Writes a surface as .stl (binary), .obj or .vtp (ParaView PolyData).
// @throw lm::Error(path, ...) for another extension or a failed write.
void writeSurface(const std::string& path, const TriMesh& mesh);

}  // namespace lm
