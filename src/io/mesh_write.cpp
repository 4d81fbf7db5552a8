// Mesh writers (binary STL, OBJ) and the extension dispatchers.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <ostream>
#include <vector>

#include "io_detail.h"
#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"

namespace lm {

namespace {

// Records are copied from memory as they are laid out in the file.
static_assert(std::endian::native == std::endian::little, "the STL writer assumes a little-endian host");

void putLe32(char* p, uint32_t v) { std::memcpy(p, &v, 4); }

void checkFloatRange(const std::string& path, const TriMesh& mesh) {
  constexpr double kMax = std::numeric_limits<float>::max();
  for (const Vec3& v : mesh.vertices)
    if (std::fabs(v.x) > kMax || std::fabs(v.y) > kMax || std::fabs(v.z) > kMax)
      throw Error(path, "cannot write: a vertex coordinate exceeds the float32 range of binary STL");
}

// One 50-byte record: normal and corners as float32, then a zero attribute count.
char* putRecord(char* p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 nrm = normalize(cross(b - a, c - a));  // zero for degenerate triangles
  const float f[12] = {float(nrm.x), float(nrm.y), float(nrm.z), float(a.x), float(a.y), float(a.z),
                       float(b.x),   float(b.y),   float(b.z),   float(c.x), float(c.y), float(c.z)};
  std::memcpy(p, f, sizeof f);
  p[48] = p[49] = 0;
  return p + 50;
}

// Appends the shortest text that reads back as exactly the same double.
void appendNumber(std::string& s, double v) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, end);
}

}  // namespace

void writeStl(const std::string& path, const TriMesh& mesh) {
  io::checkMeshForWrite(path, mesh);
  checkFloatRange(path, mesh);
  if (mesh.triangles.size() > std::numeric_limits<uint32_t>::max())
    throw Error(path, "cannot write: binary STL holds at most 2^32-1 triangles");
  writeStreamAtomically(path, [&](std::ostream& out) {
    // Must not start with "solid", or naive readers take the file for ASCII.
    char header[84];
    std::memset(header, ' ', 80);
    const char tag[] = "binary STL written by levelmorph";
    std::memcpy(header, tag, sizeof tag - 1);
    putLe32(header + 80, uint32_t(mesh.triangles.size()));
    out.write(header, sizeof header);
    // Records are assembled in chunks: one stream call per 50-byte record costs more than the encoding.
    constexpr size_t kChunk = 4096;
    std::vector<char> buf(kChunk * 50);
    for (size_t first = 0; first < mesh.triangles.size(); first += kChunk) {
      const size_t count = std::min(kChunk, mesh.triangles.size() - first);
      char* p = buf.data();
      for (size_t n = first; n < first + count; ++n) {
        const auto& t = mesh.triangles[n];
        p = putRecord(p, mesh.vertices[size_t(t[0])], mesh.vertices[size_t(t[1])], mesh.vertices[size_t(t[2])]);
      }
      out.write(buf.data(), std::streamsize(count * 50));
    }
  });
}

void writeObj(const std::string& path, const TriMesh& mesh) {
  io::checkMeshForWrite(path, mesh);
  writeStreamAtomically(path, [&](std::ostream& out) {
    std::string buf = "# written by levelmorph\n";
    auto flushIfBig = [&] {
      if (buf.size() < (1 << 20)) return;
      out.write(buf.data(), std::streamsize(buf.size()));
      buf.clear();
    };
    for (const Vec3& v : mesh.vertices) {
      buf += 'v';
      for (int k = 0; k < 3; ++k) {
        buf += ' ';
        appendNumber(buf, v[k]);
      }
      buf += '\n';
      flushIfBig();
    }
    for (const auto& t : mesh.triangles) {
      buf += 'f';
      for (int32_t i : t) {
        buf += ' ';
        buf += std::to_string(int64_t(i) + 1);
      }
      buf += '\n';
      flushIfBig();
    }
    out.write(buf.data(), std::streamsize(buf.size()));
  });
}

TriMesh readMesh(const std::string& path) {
  const std::string ext = io::lowerExtension(path);
  if (ext == ".stl") return readStl(path);
  if (ext == ".obj") return readObj(path);
  throw Error(path, "unknown mesh format " + io::quoted(ext) + "; expected .stl or .obj");
}

void writeMesh(const std::string& path, const TriMesh& mesh) {
  const std::string ext = io::lowerExtension(path);
  if (ext == ".stl") return writeStl(path, mesh);
  if (ext == ".obj") return writeObj(path, mesh);
  throw Error(path, "unknown mesh format " + io::quoted(ext) + "; expected .stl or .obj");
}

}  // namespace lm
