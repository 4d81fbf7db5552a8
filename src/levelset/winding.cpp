#include "winding.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace lm::detail {

namespace {

struct P2 {
  double u, v;
};

// Sign of the edge function of directed edge (a -> b) at lattice point s, never zero: a zero value is
// replaced by the sign under the perturbation s + (eps, eps^2). Evaluated with the endpoints in id
// order, so the two triangles sharing an edge get exactly opposite answers.
int edgeSign(int32_t ia, const P2& a, int32_t ib, const P2& b, const P2& s) {
  const bool swap = ib < ia;
  const P2& p = swap ? b : a;
  const P2& q = swap ? a : b;
  double e = (q.u - p.u) * (s.v - p.v) - (q.v - p.v) * (s.u - p.u);
  if (e == 0) e = -(q.v - p.v);
  if (e == 0) e = q.u - p.u;
  int sign = e > 0 ? 1 : -1;
  return swap ? -sign : sign;
}

struct Crossing {
  int64_t line;
  float pos;
  int8_t delta;
};

}  // namespace

ScanlineWinding::ScanlineWinding(const TriMesh& m, const Coord& dims, int axis)
    : axis_(axis), u_((axis + 1) % 3), v_((axis + 2) % 3), dims_(dims) {
  const int64_t nu = dims[u_], nv = dims[v_];
  // Crossings of each triangle, gathered per thread (in any order: each line is sorted below).
  const int nthreads = omp_get_max_threads();
  std::vector<std::vector<Crossing>> local(static_cast<size_t>(nthreads));
  const int64_t ntri = int64_t(m.triangles.size());
  // About one crossing per unit of projected area: room for that (plus a margin) per thread.
  double projected = 0;
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.vertices[size_t(t[0])], &b = m.vertices[size_t(t[1])], &c = m.vertices[size_t(t[2])];
    projected += 0.5 * std::fabs((b[u_] - a[u_]) * (c[v_] - a[v_]) - (b[v_] - a[v_]) * (c[u_] - a[u_]));
  }
  const bool parallel = ntri >= 4096;
  const double share = projected / (parallel ? nthreads : 1);
#pragma omp parallel if (parallel)
  {
    std::vector<Crossing>& xs = local[size_t(omp_get_thread_num())];
    const size_t want = size_t(std::min(share * 1.25 + 1024.0, double(nu) * double(nv)));
    xs.reserve(want);
    adviseHugePages(xs.data(), want * sizeof(Crossing));
#pragma omp for schedule(dynamic, 256)
    for (int64_t ti = 0; ti < ntri; ++ti) {
      const auto& t = m.triangles[size_t(ti)];
      const Vec3* p[3] = {&m.vertices[size_t(t[0])], &m.vertices[size_t(t[1])], &m.vertices[size_t(t[2])]};
      P2 q[3];
      for (int n = 0; n < 3; ++n) q[n] = {(*p[n])[u_], (*p[n])[v_]};
      const double area = (q[1].u - q[0].u) * (q[2].v - q[0].v) - (q[1].v - q[0].v) * (q[2].u - q[0].u);
      if (area == 0) continue;  // edge-on to the lines: its neighbours carry the crossings
      const int want = area > 0 ? 1 : -1;
      // (axis, u, v) is right-handed, so area > 0 means the normal points along +axis: the line leaves.
      const int8_t delta = area > 0 ? -1 : 1;
      const int64_t u0 = std::max<int64_t>(0, int64_t(std::ceil(std::min({q[0].u, q[1].u, q[2].u}))));
      const int64_t u1 = std::min<int64_t>(nu - 1, int64_t(std::floor(std::max({q[0].u, q[1].u, q[2].u}))));
      const int64_t v0 = std::max<int64_t>(0, int64_t(std::ceil(std::min({q[0].v, q[1].v, q[2].v}))));
      const int64_t v1 = std::min<int64_t>(nv - 1, int64_t(std::floor(std::max({q[0].v, q[1].v, q[2].v}))));
      for (int64_t vv = v0; vv <= v1; ++vv)
        for (int64_t uu = u0; uu <= u1; ++uu) {
          const P2 s{double(uu), double(vv)};
          if (edgeSign(t[0], q[0], t[1], q[1], s) != want || edgeSign(t[1], q[1], t[2], q[2], s) != want ||
              edgeSign(t[2], q[2], t[0], q[0], s) != want)
            continue;
          // Barycentric weights from the (unperturbed) sub-areas give the crossing along the axis.
          auto sub = [&](const P2& a, const P2& b) { return (b.u - a.u) * (s.v - a.v) - (b.v - a.v) * (s.u - a.u); };
          const double l0 = sub(q[1], q[2]), l1 = sub(q[2], q[0]), l2 = sub(q[0], q[1]);
          const double pos = (l0 * (*p[0])[axis] + l1 * (*p[1])[axis] + l2 * (*p[2])[axis]) / (l0 + l1 + l2);
          xs.push_back({vv * nu + uu, float(pos), delta});
        }
    }
  }
  // Counting sort by line, then by (position, delta) within each line: the result does not depend on
  // the order crossings were found in.
  const int64_t lines = nu * nv;
  offset_ = prefaultedVector<int64_t>(size_t(lines + 1), 0);
  size_t total = 0;
  for (const auto& xs : local) {
    total += xs.size();
    for (const auto& c : xs) ++offset_[size_t(c.line + 1)];
  }
  for (int64_t l = 0; l < lines; ++l) offset_[size_t(l + 1)] += offset_[size_t(l)];
  std::vector<std::pair<float, int8_t>> sorted = prefaultedVector<std::pair<float, int8_t>>(total);
  {
    std::vector<int64_t> fill;
    fill.reserve(size_t(lines));
    adviseHugePages(fill.data(), size_t(lines) * sizeof(int64_t));
    fill.assign(offset_.begin(), offset_.end() - 1);
    for (const auto& xs : local)
      for (const auto& c : xs) sorted[size_t(fill[size_t(c.line)]++)] = {c.pos, c.delta};
  }
  local = {};
  valid_ = prefaultedVector<uint8_t>(size_t(lines), 1);
  pos_ = prefaultedVector<float>(total);
  delta_ = prefaultedVector<int8_t>(total);
  size_t invalid = 0;
#pragma omp parallel for schedule(static, 4096) reduction(+ : invalid) if (lines > 65536)
  for (int64_t l = 0; l < lines; ++l) {
    const int64_t b = offset_[size_t(l)], e = offset_[size_t(l + 1)];
    if (b == e) continue;
    auto* first = sorted.data() + b;
    auto* last = sorted.data() + e;
    if (e - b == 2) {
      if (first[1] < first[0]) std::swap(first[0], first[1]);
    } else if (e - b > 2) {
      std::sort(first, last);
    }
    int sum = 0;
    for (int64_t n = b; n < e; ++n) {
      pos_[size_t(n)] = sorted[size_t(n)].first;
      delta_[size_t(n)] = sorted[size_t(n)].second;
      sum += sorted[size_t(n)].second;
    }
    if (sum != 0) {
      valid_[size_t(l)] = 0;
      ++invalid;
    }
  }
  invalidLines_ = invalid;
}

int ScanlineWinding::windingAt(const Coord& ijk, bool* valid) const {
  const int64_t line = int64_t(ijk[v_]) * dims_[u_] + ijk[u_];
  *valid = valid_[size_t(line)] != 0;
  const float x = float(ijk[axis_]);
  int w = 0;
  for (int64_t n = offset_[size_t(line)]; n < offset_[size_t(line + 1)] && pos_[size_t(n)] < x; ++n)
    w += delta_[size_t(n)];
  return w;
}

void ScanlineWinding::windingAlong(const Coord& ijk, const int32_t* pos, int count, int* w, bool* valid) const {
  const int64_t line = int64_t(ijk[v_]) * dims_[u_] + ijk[u_];
  *valid = valid_[size_t(line)] != 0;
  int64_t n = offset_[size_t(line)];
  const int64_t end = offset_[size_t(line + 1)];
  int acc = 0;
  for (int k = 0; k < count; ++k) {
    const float x = float(pos[k]);
    for (; n < end && pos_[size_t(n)] < x; ++n) acc += delta_[size_t(n)];
    w[k] = acc;
  }
}

double generalisedWinding(const TriMesh& m, const Vec3& p) {
  // Solid angle of each triangle by van Oosterom & Strackee (1983).
  double sum = 0;
  for (const auto& t : m.triangles) {
    const Vec3 a = m.vertices[size_t(t[0])] - p, b = m.vertices[size_t(t[1])] - p, c = m.vertices[size_t(t[2])] - p;
    const double la = length(a), lb = length(b), lc = length(c);
    const double det = dot(a, cross(b, c));
    const double den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
    sum += 2.0 * std::atan2(det, den);
  }
  return sum / (4.0 * std::numbers::pi);
}

}  // namespace lm::detail
