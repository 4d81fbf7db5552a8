// Private helpers of the analytic solid layer: exact 2D distances used to build the 3D primitives
// (revolution in (rho, z), extrusion along z), number formatting for specs, Euler-angle extraction.
#pragma once
#include <algorithm>
#include <cmath>
#include <string>

#include "levelmorph/solid.h"
#include "levelmorph/vec.h"

namespace lm::detail {

// sqrt(x^2 + y^2) without std::hypot's overflow care (several times slower, and solid coordinates are
// nowhere near 1e150).
inline double norm2(double x, double y) { return std::sqrt(x * x + y * y); }

struct V2 {
  double x = 0, y = 0;
};
inline V2 operator-(V2 a, V2 b) { return {a.x - b.x, a.y - b.y}; }
inline double dot2(V2 a, V2 b) { return a.x * b.x + a.y * b.y; }
inline double len2(V2 a) { return norm2(a.x, a.y); }

// Euclidean distance from p to the closed segment [a, b] (a == b allowed).
inline double segmentDistance(V2 p, V2 a, V2 b) {
  V2 ab = b - a, ap = p - a;
  double l2 = dot2(ab, ab);
  double t = l2 > 0 ? std::clamp(dot2(ap, ab) / l2, 0.0, 1.0) : 0.0;
  return len2({ap.x - t * ab.x, ap.y - t * ab.y});
}

// Signed distance to the axis-aligned rectangle |x| <= hx, |y| <= hy (exact inside and outside).
inline double boxDistance2(V2 p, double hx, double hy) {
  double qx = std::fabs(p.x) - hx, qy = std::fabs(p.y) - hy;
  return norm2(std::max(qx, 0.0), std::max(qy, 0.0)) + std::min(std::max(qx, qy), 0.0);
}

// Exact extrusion of a 2D signed distance d2 along z over |z| <= halfHeight.
inline double extrude(double d2, double z, double halfHeight) {
  double wz = std::fabs(z) - halfHeight;
  return std::min(std::max(d2, wz), 0.0) + norm2(std::max(d2, 0.0), std::max(wz, 0.0));
}

// Exact signed distance to the equilateral triangle of side `side`, centroid at the origin, one vertex
// on +x: |d| is the distance to the nearest of the three edges, the sign comes from the half-planes.
inline double equilateralTriangleDistance(V2 p, double side) {
  const double rc = side / std::sqrt(3.0);  // circumradius
  const double ri = rc * 0.5;               // inradius
  const double s3 = std::sqrt(3.0) * 0.5;
  const V2 a{rc, 0}, b{-ri, rc * s3}, c{-ri, -rc * s3};
  double d = std::min({segmentDistance(p, a, b), segmentDistance(p, b, c), segmentDistance(p, c, a)});
  // Outward edge normals: edge bc faces -x, edge ab faces 60 degrees, edge ca faces -60 degrees.
  double m = std::max({-p.x, 0.5 * p.x + s3 * p.y, 0.5 * p.x - s3 * p.y});
  return m <= ri ? -d : d;
}

// Shortest decimal text that parses back to exactly `v` ("0.1", "2", "-0.25"); -0 prints as 0.
std::string formatNumber(double v);
// Like formatNumber but rounded to 12 significant digits (angles recovered from a matrix).
std::string formatRounded(double v);

// Euler angles in degrees (about x, then y, then z, extrinsic) that reproduce the rotation of `s`.
Vec3 eulerDegOf(const Similarity& s);
bool isIdentityRotation(const Similarity& s);

}  // namespace lm::detail
