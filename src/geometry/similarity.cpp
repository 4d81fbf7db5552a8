// Similarity transforms (rotation, translation, uniform scale) and the number formatting of specs.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "levelmorph/solid.h"
#include "sdf2d.h"

namespace lm {

namespace {

Vec3 mulR(const double* r, const Vec3& p) {
  return {r[0] * p.x + r[1] * p.y + r[2] * p.z, r[3] * p.x + r[4] * p.y + r[5] * p.z,
          r[6] * p.x + r[7] * p.y + r[8] * p.z};
}
Vec3 mulRT(const double* r, const Vec3& p) {
  return {r[0] * p.x + r[3] * p.y + r[6] * p.z, r[1] * p.x + r[4] * p.y + r[7] * p.z,
          r[2] * p.x + r[5] * p.y + r[8] * p.z};
}
void mul33(const double* a, const double* b, double* out) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

// sin and cos of an angle in degrees, exact at multiples of 90 degrees (so quarter turns map axes
// onto axes without a 6e-17 residue).
void sinCosDeg(double deg, double& s, double& c) {
  double r = std::fmod(deg, 360.0);
  if (r < 0) r += 360.0;
  if (r == 0) {
    s = 0;
    c = 1;
    return;
  }
  if (r == 90) {
    s = 1;
    c = 0;
    return;
  }
  if (r == 180) {
    s = 0;
    c = -1;
    return;
  }
  if (r == 270) {
    s = -1;
    c = 0;
    return;
  }
  const double rad = deg * (std::numbers::pi / 180.0);
  s = std::sin(rad);
  c = std::cos(rad);
}

}  // namespace

Vec3 Similarity::apply(const Vec3& p) const { return mulR(r, p) * scale + t; }

Vec3 Similarity::applyInverse(const Vec3& p) const { return mulRT(r, p - t) / scale; }

Similarity Similarity::then(const Similarity& outer) const {
  Similarity s;
  mul33(outer.r, r, s.r);
  s.scale = outer.scale * scale;
  s.t = outer.apply(t);
  return s;
}

Similarity Similarity::translation(const Vec3& t) {
  Similarity s;
  s.t = t;
  return s;
}

Similarity Similarity::rotationDeg(const Vec3& xyz) {
  double sa, ca, sb, cb, sc, cc;
  sinCosDeg(xyz.x, sa, ca);
  sinCosDeg(xyz.y, sb, cb);
  sinCosDeg(xyz.z, sc, cc);
  const double rx[9] = {1, 0, 0, 0, ca, -sa, 0, sa, ca};
  const double ry[9] = {cb, 0, sb, 0, 1, 0, -sb, 0, cb};
  const double rz[9] = {cc, -sc, 0, sc, cc, 0, 0, 0, 1};
  double yx[9];
  mul33(ry, rx, yx);
  Similarity s;
  mul33(rz, yx, s.r);  // x first, then y, then z: R = Rz * Ry * Rx
  return s;
}

Similarity Similarity::scaling(double s) {
  Similarity out;
  out.scale = s;
  return out;
}

namespace detail {

std::string formatNumber(double v) {
  if (v == 0) return "0";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string formatRounded(double v) {
  double r = std::round(v * 1e9) / 1e9;
  if (r == 0) return "0";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.15g", r);
  return buf;
}

bool isIdentityRotation(const Similarity& s) {
  static const double id[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int n = 0; n < 9; ++n)
    if (s.r[n] != id[n]) return false;
  return true;
}

Vec3 eulerDegOf(const Similarity& s) {
  // R = Rz(c) Ry(b) Rx(a): R[2][0] = -sin b, R[2][1] = cos b sin a, R[2][2] = cos b cos a,
  // R[1][0] = sin c cos b, R[0][0] = cos c cos b.
  const double* R = s.r;
  const double k = 180.0 / std::numbers::pi;
  double sb = std::clamp(-R[6], -1.0, 1.0);
  double b = std::asin(sb);
  double a, c;
  if (std::sqrt(R[7] * R[7] + R[8] * R[8]) > 1e-9) {
    a = std::atan2(R[7], R[8]);
    c = std::atan2(R[3], R[0]);
  } else if (sb > 0) {  // b = +90: row 0 is (0, sin(a - c), cos(a - c)); take c = 0
    a = std::atan2(R[1], R[2]);
    c = 0;
  } else {  // b = -90: row 0 is (0, -sin(a + c), -cos(a + c)); take c = 0
    a = std::atan2(-R[1], -R[2]);
    c = 0;
  }
  return {a * k, b * k, c * k};
}

}  // namespace detail

}  // namespace lm
