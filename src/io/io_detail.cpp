#include "io_detail.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "levelmorph/error.h"

namespace lm::io {

namespace {
std::string errnoText(int e) {
  std::string s = std::strerror(e);
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Closes on every path out of the readers.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// Opens `path` for reading and returns its size; lm::Error(path, ...) unless it is a regular file. Opened
// without blocking, so that a fifo nobody writes to is refused instead of waited on forever; stat'ed on the
// open descriptor, so the file checked is the file read.
int64_t openRegular(const std::string& path, Fd& f) {
  errno = 0;
  f.fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (f.fd < 0) {
    if (errno == ENOENT) throw Error(path, "file does not exist");
    throw Error(path, "cannot open file: " + errnoText(errno ? errno : EIO));
  }
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) throw Error(path, "cannot open file: " + errnoText(errno ? errno : EIO));
  if (S_ISDIR(st.st_mode)) throw Error(path, "is a directory, not a file");
  if (!S_ISREG(st.st_mode)) {
    const char* kind = S_ISFIFO(st.st_mode) ? "pipe" : S_ISSOCK(st.st_mode) ? "socket" : "device";
    throw Error(path,
                std::string("is a ") + kind + ", not a regular file; levelmorph reads inputs from regular files only");
  }
  return int64_t(st.st_size);
}

}  // namespace

void checkRegularFile(const std::string& path) {
  Fd f{-1};
  openRegular(path, f);
}

std::string readWholeFile(const std::string& path) {
  Fd f{-1};
  const int64_t size = openRegular(path, f);
  // At most the stat'ed size: a file that grows while it is read cannot make a reader allocate without bound.
  std::string data(size_t(size), '\0');
  size_t got = 0;
  while (got < data.size()) {
    const ssize_t n = ::read(f.fd, data.data() + got, data.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw Error(path, "read failed: " + errnoText(errno ? errno : EIO));
    if (n == 0) break;  // shrank since the stat: what is there now is the file
    got += size_t(n);
  }
  data.resize(got);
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
