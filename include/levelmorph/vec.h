// Small value types for 3D geometry: Vec3 (double), Coord (int index triple), BBox.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace lm {

/// @brief A 3D vector or point, in doubles; operator[] reads x, y, z as 0, 1, 2.
struct Vec3 {
  double x = 0, y = 0, z = 0;
  constexpr Vec3() = default;
  constexpr Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
  constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vec3 operator-() const { return {-x, -y, -z}; }
  constexpr Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  constexpr Vec3 operator/(double s) const { return {x / s, y / s, z / s}; }
  Vec3& operator+=(const Vec3& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  Vec3& operator-=(const Vec3& o) {
    x -= o.x;
    y -= o.y;
    z -= o.z;
    return *this;
  }
  Vec3& operator*=(double s) {
    x *= s;
    y *= s;
    z *= s;
    return *this;
  }
  constexpr bool operator==(const Vec3& o) const { return x == o.x && y == o.y && z == o.z; }
};
inline constexpr Vec3 operator*(double s, const Vec3& v) { return v * s; }
inline constexpr double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(const Vec3& v) { return std::sqrt(dot(v, v)); }
/// @brief The squared length.
inline constexpr double length2(const Vec3& v) { return dot(v, v); }
/// @brief v scaled to length 1; the zero vector for a zero vector.
inline Vec3 normalize(const Vec3& v) {
  double l = length(v);
  return l > 0 ? v / l : Vec3{};
}
/// @brief Component-wise minimum, maximum and absolute value.
inline Vec3 vmin(const Vec3& a, const Vec3& b) { return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)}; }
inline Vec3 vmax(const Vec3& a, const Vec3& b) { return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}; }
inline Vec3 vabs(const Vec3& a) { return {std::fabs(a.x), std::fabs(a.y), std::fabs(a.z)}; }
/// @brief True when no component is NaN or infinite.
inline bool isFinite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

/// @brief Integer index triple: voxel (i, j, k) or block coordinates.
struct Coord {
  int32_t i = 0, j = 0, k = 0;
  constexpr Coord() = default;
  constexpr Coord(int32_t i_, int32_t j_, int32_t k_) : i(i_), j(j_), k(k_) {}
  constexpr int32_t operator[](int a) const { return a == 0 ? i : (a == 1 ? j : k); }
  int32_t& operator[](int a) { return a == 0 ? i : (a == 1 ? j : k); }
  constexpr Coord operator+(const Coord& o) const { return {i + o.i, j + o.j, k + o.k}; }
  constexpr Coord operator-(const Coord& o) const { return {i - o.i, j - o.j, k - o.k}; }
  constexpr bool operator==(const Coord& o) const { return i == o.i && j == o.j && k == o.k; }
  constexpr bool operator!=(const Coord& o) const { return !(*this == o); }
};

/// @brief Axis-aligned box; empty() until a point is added.
struct BBox {
  Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
  Vec3 hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
          -std::numeric_limits<double>::infinity()};
  BBox() = default;
  BBox(const Vec3& l, const Vec3& h) : lo(l), hi(h) {}
  bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
  /// @brief Grows the box to hold a point, or another box (an empty one adds nothing).
  void add(const Vec3& p) {
    lo = vmin(lo, p);
    hi = vmax(hi, p);
  }
  void add(const BBox& b) {
    if (!b.empty()) {
      add(b.lo);
      add(b.hi);
    }
  }
  /// @brief hi - lo; zero for an empty box.
  Vec3 size() const { return empty() ? Vec3{} : hi - lo; }
  Vec3 center() const { return (lo + hi) * 0.5; }
  /// @brief The largest side of size().
  double maxExtent() const {
    Vec3 s = size();
    return std::max({s.x, s.y, s.z});
  }
  /// @brief The box grown by d on every side; an empty box stays empty.
  BBox padded(double d) const { return empty() ? *this : BBox{lo - Vec3{d, d, d}, hi + Vec3{d, d, d}}; }
  /// @brief True when p lies in the closed box.
  bool contains(const Vec3& p) const {
    return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
  }
};

}  // namespace lm
