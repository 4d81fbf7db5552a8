#include "io_detail.h"

#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>

#include "levelmorph/error.h"

namespace lm::io {

namespace {
std::string errnoText(int e) {
  std::string s = std::strerror(e);
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
}  // namespace

std::string readWholeFile(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  auto st = fs::status(path, ec);
  if (st.type() == fs::file_type::not_found) throw Error(path, "file does not exist");
  if (st.type() == fs::file_type::directory) throw Error(path, "is a directory, not a file");
  errno = 0;
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw Error(path, "cannot open file: " + errnoText(errno ? errno : EIO));
  std::string data;
  if (auto size = fs::file_size(path, ec); !ec) data.reserve(size);
  // Read to EOF rather than trusting the size: pipes and growing files report none or a stale one.
  char buf[1 << 16];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f.get())) > 0) data.append(buf, n);
  if (std::ferror(f.get())) throw Error(path, "read failed: " + errnoText(errno ? errno : EIO));
  return data;
}

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::string quoted(std::string_view token) {
  constexpr size_t kMax = 32;
  std::string s = "'";
  for (size_t n = 0; n < token.size() && n < kMax; ++n) {
    auto c = static_cast<unsigned char>(token[n]);
    s += (c >= 0x20 && c < 0x7f) ? char(c) : '?';
  }
  if (token.size() > kMax) s += "...";
  return s + "'";
}

bool parseDouble(std::string_view s, double& out) {
  // from_chars rejects '+', which some exporters write before exponents and mantissas alike.
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && s.front() == '-') return false;
  }
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size();
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t n = 0; n < a.size(); ++n)
    if (std::tolower(static_cast<unsigned char>(a[n])) != std::tolower(static_cast<unsigned char>(b[n]))) return false;
  return true;
}

void checkMeshForWrite(const std::string& path, const TriMesh& mesh) {
  const auto nv = int64_t(mesh.vertices.size());
  for (size_t v = 0; v < mesh.vertices.size(); ++v)
    if (!isFinite(mesh.vertices[v]))
      throw Error(path, "cannot write: vertex " + std::to_string(v) + " has a non-finite coordinate");
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int32_t i : mesh.triangles[t])
      if (uint64_t(int64_t(i)) >= uint64_t(nv))  // one test: negative ids wrap beyond nv
        throw Error(path, "cannot write: triangle " + std::to_string(t) + " references vertex " + std::to_string(i) +
                              " but the mesh has " + std::to_string(nv) + " vertices");
}

int32_t VertexWelder::add(const Vec3& p) {
  // Adding +0.0 turns -0.0 into +0.0: they are the same position but have different bits.
  Key k{std::bit_cast<uint64_t>(p.x + 0.0), std::bit_cast<uint64_t>(p.y + 0.0), std::bit_cast<uint64_t>(p.z + 0.0)};
  auto [it, inserted] = index_.try_emplace(k, int32_t(mesh_.vertices.size()));
  if (inserted) mesh_.vertices.push_back(p);
  return it->second;
}

size_t VertexWelder::KeyHash::operator()(const Key& k) const {
  // Boost-style combine; coordinates of neighbouring vertices share high bits, so mix all of them.
  uint64_t h = k.x * 0x9E3779B97F4A7C15ull;
  h ^= k.y + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
  h ^= k.z + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
  return size_t(h ^ (h >> 29));
}

}  // namespace lm::io
