// Reading and writing triangle meshes: STL (binary and ASCII, several solids per file) and OBJ.
// Readers validate everything (truncation, garbage, NaN/inf, zero triangles, bad indices) and throw
// lm::Error naming the file and the problem. Writers write to "<path>.tmp" and rename on success, so a
// failed write never leaves a file that looks complete.
#pragma once
#include <string>

#include "levelmorph/trimesh.h"

namespace lm {

// Dispatches on the extension (.stl, .obj; case-insensitive). STL vertices are welded by exact position.
TriMesh readMesh(const std::string& path);
TriMesh readStl(const std::string& path);
TriMesh readObj(const std::string& path);
// In-memory parsers (used by the fuzzers); `name` is used in error messages.
TriMesh parseStl(const char* data, size_t size, const std::string& name);
TriMesh parseObj(const char* data, size_t size, const std::string& name);

void writeStl(const std::string& path, const TriMesh& mesh);  // binary STL
// The mesh readStl returns for the file writeStl(path, mesh) writes, without the file: coordinates rounded
// to float32, vertices welded by exact position in triangle order. What a caller that keeps a shape it
// has just written uses in place of reading the file back.
TriMesh stlRoundTrip(const TriMesh& mesh);
void writeObj(const std::string& path, const TriMesh& mesh);
// Dispatches on the extension (.stl, .obj).
void writeMesh(const std::string& path, const TriMesh& mesh);

}  // namespace lm
