// STL reader: binary and ASCII (any number of solid ... endsolid blocks), welded by exact position.
#include <bit>
#include <cstring>
#include <limits>
#include <string_view>

#include "io_detail.h"
#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"

namespace lm {

namespace {

constexpr size_t kHeaderBytes = 84;  // 80-byte comment + uint32 triangle count
constexpr size_t kRecordBytes = 50;  // normal, 3 vertices (12 float32) + uint16 attribute

uint32_t le32(const char* p) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  return uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
}

float leFloat(const char* p) { return std::bit_cast<float>(le32(p)); }

// A coordinate as a float32 field stores it. Through a volatile because GCC 12.2 at -O2 vectorises the
// round trip double -> float -> double of two neighbouring coordinates and then folds it away: x and y
// came back unrounded, and the frames' hashes differed from those of their STL files.
double asFloat32(double x) {
  volatile float f = float(x);
  return f;
}

TriMesh parseBinary(const char* data, uint32_t count, const std::string& name) {
  if (count == 0) throw Error(name, "binary STL has zero triangles");
  // Welded indices are int32 and a triangle can add 3 vertices.
  if (count > uint32_t(std::numeric_limits<int32_t>::max() / 3))
    throw Error(name, "binary STL has " + std::to_string(count) + " triangles, more than levelmorph supports");
  TriMesh mesh;
  mesh.triangles.reserve(count);
  io::VertexWelder weld(mesh);
  for (uint32_t t = 0; t < count; ++t) {
    // The stored normal is skipped: many exporters write zeros, and the winding is authoritative.
    const char* p = data + kHeaderBytes + size_t(t) * kRecordBytes + 12;
    std::array<int32_t, 3> tri;
    for (int c = 0; c < 3; ++c, p += 12) {
      Vec3 v{leFloat(p), leFloat(p + 4), leFloat(p + 8)};
      if (!isFinite(v)) throw Error(name, "triangle " + std::to_string(t + 1) + " has a non-finite vertex coordinate");
      tri[c] = weld.add(v);
    }
    mesh.triangles.push_back(tri);
  }
  return mesh;
}

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

// ASCII STL never contains control characters other than whitespace; binary floats almost always do.
bool hasBinaryBytes(const char* data, size_t size) {
  for (size_t n = 0; n < size; ++n) {
    auto c = static_cast<unsigned char>(data[n]);
    if ((c < 0x20 && !isSpace(char(c))) || c == 0x7f) return true;
  }
  return false;
}

bool startsWithSolid(const char* data, size_t size) {
  size_t n = 0;
  while (n < size && isSpace(data[n])) ++n;
  return size - n >= 5 && io::iequals(std::string_view(data + n, 5), "solid") &&
         (size - n == 5 || isSpace(data[n + 5]));
}

// Whitespace-separated tokens with line numbers for error messages.
class Tokens {
 public:
  Tokens(const char* data, size_t size) : p_(data), end_(data + size) {}
  std::string_view next() {
    while (p_ < end_ && isSpace(*p_)) line_ += *p_++ == '\n';
    const char* start = p_;
    while (p_ < end_ && !isSpace(*p_)) ++p_;
    return {start, size_t(p_ - start)};
  }
  // Solid names are free text up to the end of the line.
  void skipLine() {
    while (p_ < end_ && *p_ != '\n') ++p_;
  }
  long line() const { return line_; }

 private:
  const char* p_;
  const char* end_;
  long line_ = 1;
};

class AsciiParser {
 public:
  AsciiParser(const char* data, size_t size, const std::string& name) : tok_(data, size), name_(name) {}

  TriMesh parse() {
    for (std::string_view t = tok_.next(); !t.empty(); t = tok_.next()) {
      if (!io::iequals(t, "solid")) fail("expected 'solid'", t);
      tok_.skipLine();
      parseSolid();
    }
    if (mesh_.triangles.empty()) throw Error(name_, "ASCII STL has zero triangles");
    return std::move(mesh_);
  }

 private:
  [[noreturn]] void fail(const std::string& expected, std::string_view found) {
    std::string where = "ASCII STL line " + std::to_string(tok_.line()) + ": ";
    if (found.empty()) throw Error(name_, where + "unexpected end of file (truncated?), " + expected);
    throw Error(name_, where + expected + " but found " + io::quoted(found));
  }
  void expect(std::string_view word) {
    std::string_view t = tok_.next();
    if (!io::iequals(t, word)) fail("expected '" + std::string(word) + "'", t);
  }
  double number(const char* what) {
    std::string_view t = tok_.next();
    double v;
    if (!io::parseDouble(t, v)) fail(std::string("expected a number for the ") + what, t);
    return v;
  }
  void parseSolid() {
    for (std::string_view t = tok_.next();; t = tok_.next()) {
      if (io::iequals(t, "endsolid")) return tok_.skipLine();
      if (!io::iequals(t, "facet")) fail("expected 'facet' or 'endsolid'", t);
      parseFacet();
    }
  }
  void parseFacet() {
    expect("normal");
    for (int a = 0; a < 3; ++a) number("facet normal");  // recomputed from the winding, like binary
    expect("outer");
    expect("loop");
    std::array<int32_t, 3> tri;
    for (int c = 0; c < 3; ++c) {
      expect("vertex");
      Vec3 v;
      for (int a = 0; a < 3; ++a) v[a] = number("vertex coordinate");
      if (!isFinite(v))
        throw Error(name_, "ASCII STL line " + std::to_string(tok_.line()) + ": vertex has a non-finite coordinate");
      tri[c] = weld_.add(v);
    }
    expect("endloop");
    expect("endfacet");
    if (mesh_.triangles.size() >= size_t(std::numeric_limits<int32_t>::max() / 3))
      throw Error(name_, "ASCII STL has more triangles than levelmorph supports");
    mesh_.triangles.push_back(tri);
  }

  Tokens tok_;
  const std::string& name_;
  TriMesh mesh_;
  io::VertexWelder weld_{mesh_};
};

}  // namespace

TriMesh parseStl(const char* data, size_t size, const std::string& name) {
  if (size == 0) throw Error(name, "empty file");
  // The size check comes first: binary files may well start with "solid" (some exporters do that).
  const uint64_t count = size >= kHeaderBytes ? le32(data + 80) : 0;
  const uint64_t expected = kHeaderBytes + kRecordBytes * count;
  if (size >= kHeaderBytes && expected == size) return parseBinary(data, uint32_t(count), name);
  const bool text = !hasBinaryBytes(data, size);
  if (text && startsWithSolid(data, size)) return AsciiParser(data, size, name).parse();
  if (text) throw Error(name, "not an STL file: text that does not start with 'solid'");
  if (size < kHeaderBytes)
    throw Error(name, "not an STL file: too short for a binary header (" + std::to_string(size) + " bytes)");
  const uint64_t held = (size - kHeaderBytes) / kRecordBytes;
  if (size < expected)
    throw Error(name, "truncated binary STL: header says " + std::to_string(count) + " triangles but file holds " +
                          std::to_string(held));
  throw Error(name, "binary STL size mismatch: header says " + std::to_string(count) + " triangles (" +
                        std::to_string(expected) + " bytes) but the file has " + std::to_string(size) + " bytes");
}

TriMesh stlRoundTrip(const TriMesh& mesh) {
  // As writeStl stores a corner (float32) and parseBinary reads it back (welded in triangle order).
  TriMesh out;
  out.triangles.reserve(mesh.triangles.size());
  io::VertexWelder weld(out);
  for (const auto& t : mesh.triangles) {
    std::array<int32_t, 3> tri;
    for (int c = 0; c < 3; ++c) {
      const Vec3& v = mesh.vertices[size_t(t[size_t(c)])];
      tri[size_t(c)] = weld.add(Vec3{asFloat32(v.x), asFloat32(v.y), asFloat32(v.z)});
    }
    out.triangles.push_back(tri);
  }
  return out;
}

TriMesh readStl(const std::string& path) {
  std::string data = io::readWholeFile(path);
  return parseStl(data.data(), data.size(), path);
}

}  // namespace lm
