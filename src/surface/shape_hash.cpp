// The canonical surface hash (include/levelmorph/shape_hash.h). It lives in the surface layer, below the
// store, so that the workflow layer can hash the frames it writes while it still holds them.
#include "levelmorph/shape_hash.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

namespace lm {

uint64_t fnv1a64(const void* data, size_t size, uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string shapeHash(const TriMesh& mesh) {
  using Q = std::array<int64_t, 3>;
  const double scale = double(1 << 20);
  auto quant = [&](const Vec3& v) {
    return Q{std::llround(v.x * scale), std::llround(v.y * scale), std::llround(v.z * scale)};
  };
  std::vector<std::array<Q, 3>> tris;
  tris.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    std::array<Q, 3> q{quant(mesh.vertices[size_t(t[0])]), quant(mesh.vertices[size_t(t[1])]),
                       quant(mesh.vertices[size_t(t[2])])};
    if (q[0] == q[1] || q[1] == q[2] || q[0] == q[2]) continue;  // collapsed by quantisation
    int m = 0;
    for (int i = 1; i < 3; ++i)
      if (q[size_t(i)] < q[size_t(m)]) m = i;
    std::rotate(q.begin(), q.begin() + m, q.end());
    tris.push_back(q);
  }
  std::sort(tris.begin(), tris.end());
  tris.erase(std::unique(tris.begin(), tris.end()), tris.end());
  uint64_t h = fnv1a64(tris.data(), tris.size() * sizeof(tris[0]));
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", (unsigned long long)h);
  return buf;
}

}  // namespace lm
