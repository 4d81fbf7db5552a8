// Wavefront OBJ reader: only geometry matters here, so `v` and `f` are read and every other
// statement (vt, vn, g, o, s, usemtl, mtllib, l, ...) is ignored.
#include <charconv>
#include <limits>
#include <string_view>
#include <vector>

#include "io_detail.h"
#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"

namespace lm {

namespace {

bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Splits off the next blank-separated token of a line.
std::string_view nextToken(std::string_view& rest) {
  size_t b = 0;
  while (b < rest.size() && isBlank(rest[b])) ++b;
  size_t e = b;
  while (e < rest.size() && !isBlank(rest[e])) ++e;
  std::string_view t = rest.substr(b, e - b);
  rest.remove_prefix(e);
  return t;
}

class ObjParser {
 public:
  explicit ObjParser(const std::string& name) : name_(name) {}

  TriMesh parse(std::string_view text) {
    while (!text.empty()) {
      size_t eol = text.find('\n');
      std::string_view line = text.substr(0, eol);
      text.remove_prefix(eol == std::string_view::npos ? text.size() : eol + 1);
      ++line_;
      if (size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
      std::string_view kind = nextToken(line);
      if (kind == "v") vertex(line);
      if (kind == "f") face(line);
    }
    if (mesh_.triangles.empty()) throw Error(name_, "OBJ has no faces");
    checkForwardIndices();
    return std::move(mesh_);
  }

 private:
  [[noreturn]] void fail(const std::string& problem) const {
    throw Error(name_, "OBJ line " + std::to_string(line_) + ": " + problem);
  }

  void vertex(std::string_view rest) {
    Vec3 v;
    for (int a = 0; a < 3; ++a) {
      std::string_view t = nextToken(rest);
      if (t.empty()) fail("vertex needs 3 coordinates");
      if (!io::parseDouble(t, v[a])) fail("bad vertex coordinate " + io::quoted(t));
    }
    if (!isFinite(v)) fail("vertex has a non-finite coordinate");
    if (mesh_.vertices.size() >= size_t(std::numeric_limits<int32_t>::max()))
      fail("more vertices than levelmorph supports");
    mesh_.vertices.push_back(v);  // any w or colour components after x y z are ignored
  }

  // "i", "i/t", "i//n" or "i/t/n": only the position index matters.
  int32_t index(std::string_view t) {
    std::string_view head = t.substr(0, t.find('/'));
    int64_t i = 0;
    auto [end, ec] = std::from_chars(head.data(), head.data() + head.size(), i);
    if (ec != std::errc() || end != head.data() + head.size()) fail("bad face index " + io::quoted(t));
    const auto nv = int64_t(mesh_.vertices.size());
    if (i == 0) fail("face index 0 is invalid (OBJ indices start at 1)");
    if (i < 0) {
      // Relative to the vertices read so far. Compared as i < -nv: -i overflows for i = -2^63.
      if (i < -nv)
        fail("relative face index " + std::to_string(i) + " is out of range (" + std::to_string(nv) +
             " vertices so far)");
      return int32_t(nv + i);
    }
    if (i > std::numeric_limits<int32_t>::max()) fail("face index " + std::to_string(i) + " is out of range");
    return int32_t(i - 1);  // positive indices may point ahead; checked once all vertices are read
  }

  void face(std::string_view rest) {
    poly_.clear();
    for (std::string_view t = nextToken(rest); !t.empty(); t = nextToken(rest)) poly_.push_back(index(t));
    if (poly_.size() < 3) fail("face has " + std::to_string(poly_.size()) + " vertices; a face needs at least 3");
    // Fan triangulation: exact for the convex polygons exporters write.
    for (size_t n = 1; n + 1 < poly_.size(); ++n) {
      mesh_.triangles.push_back({poly_[0], poly_[n], poly_[n + 1]});
      triangleLine_.push_back(line_);
    }
  }

  void checkForwardIndices() {
    const auto nv = int64_t(mesh_.vertices.size());
    for (size_t t = 0; t < mesh_.triangles.size(); ++t)
      for (int32_t i : mesh_.triangles[t])
        if (i >= nv) {
          line_ = triangleLine_[t];
          fail("face index " + std::to_string(int64_t(i) + 1) + " is out of range (the file has " + std::to_string(nv) +
               " vertices)");
        }
  }

  const std::string& name_;
  long line_ = 0;
  TriMesh mesh_;
  std::vector<int32_t> poly_;
  std::vector<long> triangleLine_;  // source line of each triangle, for the deferred range check
};

}  // namespace

TriMesh parseObj(const char* data, size_t size, const std::string& name) {
  if (size == 0) throw Error(name, "empty file");
  return ObjParser(name).parse(std::string_view(data, size));
}

TriMesh readObj(const std::string& path) {
  std::string data = io::readWholeFile(path);
  return parseObj(data.data(), data.size(), path);
}

}  // namespace lm
