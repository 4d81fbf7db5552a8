// Helpers shared by the mesh and VTK readers/writers (internal to lm_io).
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>

#include "levelmorph/trimesh.h"

namespace lm::io {

// The whole file as bytes, at most its stat'ed size; lm::Error(path, ...) when missing, not a regular
// file (a directory, device, pipe or socket: /dev/zero or a fifo would never end), or unreadable.
std::string readWholeFile(const std::string& path);
// The same checks without reading, for readers that open the file themselves (OpenVDB).
void checkRegularFile(const std::string& path);
// ".stl" for "Part.STL"; empty when the name has no extension.
std::string lowerExtension(const std::string& path);
// `token` quoted for an error message: at most a few dozen printable characters, so hostile input
// cannot put newlines or megabytes into the one-line lm::Error.
std::string quoted(std::string_view token);
// Parses the whole of `s` as a decimal number (a leading '+' allowed). nan/inf parse; callers check.
bool parseDouble(std::string_view s, double& out);
bool iequals(std::string_view a, std::string_view b);
// Throws lm::Error(path, ...) unless every triangle index is in range and every vertex finite, so
// writers fail before creating any file.
void checkMeshForWrite(const std::string& path, const TriMesh& mesh);

// Merges vertices at exactly the same position, so STL triangle soups become indexed meshes.
class VertexWelder {
 public:
  explicit VertexWelder(TriMesh& mesh) : mesh_(mesh) {}
  int32_t add(const Vec3& p);

 private:
  struct Key {
    uint64_t x, y, z;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    size_t operator()(const Key& k) const;
  };
  TriMesh& mesh_;
  std::unordered_map<Key, int32_t, KeyHash> index_;
};

}  // namespace lm::io
