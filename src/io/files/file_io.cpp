// Files by extension (include/levelmorph/file_io.h). A library of its own above lm_io: it reaches the
// OpenVDB loader (lm_vdb), whose module links lm_io, and the solid parser (lm_geometry).
#include "levelmorph/file_io.h"

#include "../io_detail.h"
#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/vdb_io.h"
#include "levelmorph/vtk_io.h"

namespace lm {

std::string fileExtension(const std::string& path) { return io::lowerExtension(path); }

Solid loadSolid(const std::string& input) {
  if (isSolidSpec(input)) return parseSolidSpec(input);
  return Solid::mesh(readMesh(input), input);
}

bool isGridFile(const std::string& path) {
  const std::string e = fileExtension(path);
  return e == ".vdb" || e == ".vti";
}

SdfGrid readGrid(const std::string& path) {
  const std::string e = fileExtension(path);
  if (e == ".vdb") return readVdb(path);
  if (e == ".vti") return readVti(path);
  throw Error(path, "unknown grid format '" + e + "'; use .vdb or .vti");
}

void writeGrid(const std::string& path, const SdfGrid& grid) {
  const std::string e = fileExtension(path);
  if (e == ".vdb") return writeVdb(path, grid);
  if (e == ".vti") return writeVti(path, grid);
  throw Error(path, "unknown grid format '" + e + "'; use .vdb or .vti");
}

void writeSurface(const std::string& path, const TriMesh& mesh) {
  const std::string e = fileExtension(path);
  if (e == ".vtp") return writeVtp(path, mesh);
  if (e == ".stl" || e == ".obj") return writeMesh(path, mesh);
  throw Error(path, "unknown surface format '" + e + "'; use .stl, .obj or .vtp");
}

}  // namespace lm
