// Analytic solids: primitives with exact signed distance, similarity transforms, CSG.
//
// Distances (negative inside):
//   - primitives are exact everywhere (inside and outside);
//   - a transform x_world = s R x + t gives d(p) = s * d_child(inverse(p)), exact when the child is;
//   - CSG: union = min, intersection = max, difference = max(a, -b). These are 1-Lipschitz and never
//     exceed the true distance in magnitude (|d| <= true distance), have the correct sign everywhere,
//     and are exact outside a union of exact operands. Re-initialisation makes them exact.
#include "levelmorph/solid.h"

#include <cmath>
#include <memory>
#include <string>
#include <utility>

#include "levelmorph/error.h"
#include "sdf2d.h"

namespace lm {

using detail::formatNumber;
using detail::V2;

namespace {

const char* kindName(SolidKind k) {
  switch (k) {
    case SolidKind::Sphere:
      return "sphere";
    case SolidKind::Box:
      return "box";
    case SolidKind::Cylinder:
      return "cylinder";
    case SolidKind::Cone:
      return "cone";
    case SolidKind::Torus:
      return "torus";
    case SolidKind::Prism:
      return "prism";
    case SolidKind::Capsule:
      return "capsule";
    case SolidKind::Mesh:
      return "mesh";
    case SolidKind::Union:
      return "union";
    case SolidKind::Intersection:
      return "intersection";
    case SolidKind::Difference:
      return "difference";
    case SolidKind::Transform:
      return "transform";
  }
  return "solid";
}

bool isPrimitive(SolidKind k) {
  return k == SolidKind::Sphere || k == SolidKind::Box || k == SolidKind::Cylinder || k == SolidKind::Cone ||
         k == SolidKind::Torus || k == SolidKind::Prism || k == SolidKind::Capsule;
}

void requirePositive(const char* primitive, const char* key, double v) {
  if (!(v > 0) || !std::isfinite(v))
    throw Error(primitive,
                std::string("parameter '") + key + "' must be a positive finite number (got " + formatNumber(v) + ")");
}

double distanceOf(const Solid::Node& n, const Vec3& p);

// The box's distance, one select per statement so that the batch loop vectorises; the point-wise
// distance uses it too, so both give the same values.
inline double boxDistance(const Vec3& p, double hx, double hy, double hz) {
  const double dx = std::fabs(p.x) - hx, dy = std::fabs(p.y) - hy, dz = std::fabs(p.z) - hz;
  const double ox = dx > 0 ? dx : 0.0, oy = dy > 0 ? dy : 0.0, oz = dz > 0 ? dz : 0.0;
  double inner = dx > dy ? dx : dy;
  inner = inner > dz ? inner : dz;
  inner = inner < 0 ? inner : 0.0;
  return std::sqrt(ox * ox + oy * oy + oz * oz) + inner;
}

double csgDistance(const Solid::Node& n, const Vec3& p) {
  switch (n.kind) {
    case SolidKind::Union: {
      double d = distanceOf(n.children[0].node(), p);
      for (size_t c = 1; c < n.children.size(); ++c) d = std::min(d, distanceOf(n.children[c].node(), p));
      return d;
    }
    case SolidKind::Intersection: {
      double d = distanceOf(n.children[0].node(), p);
      for (size_t c = 1; c < n.children.size(); ++c) d = std::max(d, distanceOf(n.children[c].node(), p));
      return d;
    }
    default:  // Difference
      return std::max(distanceOf(n.children[0].node(), p), -distanceOf(n.children[1].node(), p));
  }
}

double distanceOf(const Solid::Node& n, const Vec3& p) {
  const auto& q = n.params;
  switch (n.kind) {
    case SolidKind::Sphere:
      return length(p) - q[0];
    case SolidKind::Box:
      return boxDistance(p, q[0] * 0.5, q[1] * 0.5, q[2] * 0.5);
    case SolidKind::Cylinder:
      return detail::boxDistance2({detail::norm2(p.x, p.y), p.z}, q[0], q[1] * 0.5);
    case SolidKind::Cone: {
      // Meridian half-plane (rho >= 0, z): the section is the triangle (0,-h/2), (r,-h/2), (0,h/2).
      // Its edge on the axis is not part of the surface, so |d| is the distance to the base segment and
      // the slant segment only; the sign is membership of the triangle.
      const double r = q[0], h = q[1], hh = 0.5 * h;
      V2 x{detail::norm2(p.x, p.y), p.z};
      double d =
          std::min(detail::segmentDistance(x, {0, -hh}, {r, -hh}), detail::segmentDistance(x, {r, -hh}, {0, hh}));
      bool in = x.y >= -hh && x.x * h + (x.y + hh) * r <= r * h;
      return in ? -d : d;
    }
    case SolidKind::Torus:
      return detail::norm2(detail::norm2(p.x, p.y) - q[0], p.z) - q[1];
    case SolidKind::Prism:
      return detail::extrude(detail::equilateralTriangleDistance({p.x, p.y}, q[0]), p.z, q[1] * 0.5);
    case SolidKind::Capsule: {
      double z = std::clamp(p.z, -0.5 * q[1], 0.5 * q[1]);
      return length(Vec3{p.x, p.y, p.z - z}) - q[0];
    }
    case SolidKind::Mesh:
      throw Error("solid",
                  "the solid has a mesh leaf ('" + n.name + "') with no closed-form distance; rasterise it instead");
    case SolidKind::Transform:
      return n.xf.scale * distanceOf(n.children[0].node(), n.xf.applyInverse(p));
    case SolidKind::Union:
    case SolidKind::Intersection:
    case SolidKind::Difference:
      return csgDistance(n, p);
  }
  return 0;
}

// distanceOf over a batch of points, node by node.
void distancesOf(const Solid::Node& n, const Vec3* p, size_t count, double* out) {
  const auto& q = n.params;
  switch (n.kind) {
    case SolidKind::Sphere:
      for (size_t i = 0; i < count; ++i) out[i] = length(p[i]) - q[0];
      return;
    case SolidKind::Box: {
      const double hx = q[0] * 0.5, hy = q[1] * 0.5, hz = q[2] * 0.5;
#pragma omp simd
      for (size_t i = 0; i < count; ++i) out[i] = boxDistance(p[i], hx, hy, hz);
      return;
    }
    case SolidKind::Transform: {
      std::vector<Vec3> local(count);
      for (size_t i = 0; i < count; ++i) local[i] = n.xf.applyInverse(p[i]);
      distancesOf(n.children[0].node(), local.data(), count, out);
      for (size_t i = 0; i < count; ++i) out[i] *= n.xf.scale;
      return;
    }
    case SolidKind::Union:
    case SolidKind::Intersection:
    case SolidKind::Difference: {
      distancesOf(n.children[0].node(), p, count, out);
      std::vector<double> other(count);
      for (size_t c = 1; c < n.children.size(); ++c) {
        distancesOf(n.children[c].node(), p, count, other.data());
        for (size_t i = 0; i < count; ++i)
          out[i] = n.kind == SolidKind::Union          ? std::min(out[i], other[i])
                   : n.kind == SolidKind::Intersection ? std::max(out[i], other[i])
                                                       : std::max(out[i], -other[i]);
      }
      return;
    }
    default:  // the other primitives (and a mesh leaf, which throws) point by point
      for (size_t i = 0; i < count; ++i) out[i] = distanceOf(n, p[i]);
  }
}

bool analyticOf(const Solid::Node& n) {
  if (n.kind == SolidKind::Mesh) return false;
  for (const auto& c : n.children)
    if (!analyticOf(c.node())) return false;
  return true;
}

BBox boundsOf(const Solid::Node& n) {
  const auto& q = n.params;
  auto sym = [](double x, double y, double z) { return BBox{{-x, -y, -z}, {x, y, z}}; };
  switch (n.kind) {
    case SolidKind::Sphere:
      return sym(q[0], q[0], q[0]);
    case SolidKind::Box:
      return sym(0.5 * q[0], 0.5 * q[1], 0.5 * q[2]);
    case SolidKind::Cylinder:
    case SolidKind::Cone:
      return sym(q[0], q[0], 0.5 * q[1]);
    case SolidKind::Torus:
      return sym(q[0] + q[1], q[0] + q[1], q[1]);
    case SolidKind::Prism: {
      const double rc = q[0] / std::sqrt(3.0);
      return BBox{{-0.5 * rc, -0.5 * q[0], -0.5 * q[1]}, {rc, 0.5 * q[0], 0.5 * q[1]}};
    }
    case SolidKind::Capsule:
      return sym(q[0], q[0], 0.5 * q[1] + q[0]);
    case SolidKind::Mesh:
      return n.mesh ? n.mesh->bounds() : BBox{};
    case SolidKind::Union: {
      BBox b;
      for (const auto& c : n.children) b.add(boundsOf(c.node()));
      return b;
    }
    case SolidKind::Intersection: {
      BBox b = boundsOf(n.children[0].node());
      for (size_t c = 1; c < n.children.size() && !b.empty(); ++c) {
        BBox o = boundsOf(n.children[c].node());
        if (o.empty()) return BBox{};
        b.lo = vmax(b.lo, o.lo);
        b.hi = vmin(b.hi, o.hi);
      }
      return b.empty() ? BBox{} : b;
    }
    case SolidKind::Difference:
      return boundsOf(n.children[0].node());
    case SolidKind::Transform: {
      BBox c = boundsOf(n.children[0].node());
      if (c.empty()) return c;
      BBox b;
      for (int k = 0; k < 8; ++k)
        b.add(n.xf.apply({k & 1 ? c.hi.x : c.lo.x, k & 2 ? c.hi.y : c.lo.y, k & 4 ? c.hi.z : c.lo.z}));
      return b;
    }
  }
  return {};
}

std::string primitiveSpec(const Solid::Node& n) {
  const auto& q = n.params;
  auto f = formatNumber;
  switch (n.kind) {
    case SolidKind::Sphere:
      return "sphere:r=" + f(q[0]);
    case SolidKind::Box:
      if (q[0] == q[1] && q[1] == q[2]) return "box:size=" + f(q[0]);
      return "box:size=" + f(q[0]) + "," + f(q[1]) + "," + f(q[2]);
    case SolidKind::Cylinder:
      return "cylinder:r=" + f(q[0]) + ",h=" + f(q[1]);
    case SolidKind::Cone:
      return "cone:r=" + f(q[0]) + ",h=" + f(q[1]);
    case SolidKind::Torus:
      return "torus:R=" + f(q[0]) + ",r=" + f(q[1]);
    case SolidKind::Prism:
      return "prism:side=" + f(q[0]) + ",h=" + f(q[1]);
    case SolidKind::Capsule:
      return "capsule:r=" + f(q[0]) + ",h=" + f(q[1]);
    default:
      return kindName(n.kind);
  }
}

// "at=x,y,z,rot=a,b,c,scale=s", leaving out identity parts; empty for the identity.
std::string placementSpec(const Similarity& s) {
  std::string out;
  auto sep = [&] {
    if (!out.empty()) out += ",";
  };
  if (!(s.t == Vec3{})) {
    sep();
    out += "at=" + formatNumber(s.t.x) + "," + formatNumber(s.t.y) + "," + formatNumber(s.t.z);
  }
  if (!detail::isIdentityRotation(s)) {
    Vec3 e = detail::eulerDegOf(s);
    sep();
    out += "rot=" + detail::formatRounded(e.x) + "," + detail::formatRounded(e.y) + "," + detail::formatRounded(e.z);
  }
  if (s.scale != 1) {
    sep();
    out += "scale=" + formatNumber(s.scale);
  }
  return out;
}

std::string describeOf(const Solid::Node& n) {
  if (isPrimitive(n.kind)) return primitiveSpec(n);
  switch (n.kind) {
    case SolidKind::Mesh:
      return "mesh(" + n.name + ")";
    case SolidKind::Transform: {
      const Solid::Node& c = n.children[0].node();
      std::string place = placementSpec(n.xf);
      if (isPrimitive(c.kind)) return place.empty() ? primitiveSpec(c) : primitiveSpec(c) + "," + place;
      return "transform(" + describeOf(c) + (place.empty() ? "" : ", " + place) + ")";
    }
    default: {
      std::string out = std::string(kindName(n.kind)) + "(";
      for (size_t c = 0; c < n.children.size(); ++c) out += (c ? ", " : "") + describeOf(n.children[c].node());
      return out + ")";
    }
  }
}

void checkSimilarity(const Similarity& s) {
  if (!(s.scale > 0) || !std::isfinite(s.scale))
    throw Error("transform", "scale must be a positive finite number (got " + formatNumber(s.scale) + ")");
  if (!isFinite(s.t)) throw Error("transform", "translation must be finite");
  for (double v : s.r)
    if (!std::isfinite(v)) throw Error("transform", "rotation must be finite");
  // Orthonormal with determinant +1 (a proper rotation), to a tolerance that admits rounding.
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double d = s.r[3 * i] * s.r[3 * j] + s.r[3 * i + 1] * s.r[3 * j + 1] + s.r[3 * i + 2] * s.r[3 * j + 2];
      if (std::fabs(d - (i == j ? 1.0 : 0.0)) > 1e-6) throw Error("transform", "rotation matrix is not orthonormal");
    }
  const double* r = s.r;
  double det =
      r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) + r[2] * (r[3] * r[7] - r[4] * r[6]);
  if (det < 0) throw Error("transform", "rotation matrix is a reflection (determinant -1)");
}

}  // namespace

namespace {
std::shared_ptr<Solid::Node> newNode(SolidKind kind) {
  auto n = std::make_shared<Solid::Node>();
  n->kind = kind;
  return n;
}
}  // namespace

Solid Solid::sphere(double r) {
  requirePositive("sphere", "r", r);
  auto n = newNode(SolidKind::Sphere);
  n->params = {r};
  return Solid(std::move(n));
}

Solid Solid::box(const Vec3& size) {
  for (int a = 0; a < 3; ++a)
    if (!(size[a] > 0) || !std::isfinite(size[a]))
      throw Error("box", "parameter 'size' must be positive finite numbers (got " + formatNumber(size.x) + "," +
                             formatNumber(size.y) + "," + formatNumber(size.z) + ")");
  auto n = newNode(SolidKind::Box);
  n->params = {size.x, size.y, size.z};
  return Solid(std::move(n));
}

Solid Solid::cylinder(double r, double height) {
  requirePositive("cylinder", "r", r);
  requirePositive("cylinder", "h", height);
  auto n = newNode(SolidKind::Cylinder);
  n->params = {r, height};
  return Solid(std::move(n));
}

Solid Solid::cone(double r, double height) {
  requirePositive("cone", "r", r);
  requirePositive("cone", "h", height);
  auto n = newNode(SolidKind::Cone);
  n->params = {r, height};
  return Solid(std::move(n));
}

Solid Solid::torus(double major, double minor) {
  requirePositive("torus", "R", major);
  requirePositive("torus", "r", minor);
  if (!(minor < major))
    throw Error("torus", "parameter 'r' (minor radius, " + formatNumber(minor) +
                             ") must be smaller than 'R' (major radius, " + formatNumber(major) + ")");
  auto n = newNode(SolidKind::Torus);
  n->params = {major, minor};
  return Solid(std::move(n));
}

Solid Solid::prism(double side, double height) {
  requirePositive("prism", "side", side);
  requirePositive("prism", "h", height);
  auto n = newNode(SolidKind::Prism);
  n->params = {side, height};
  return Solid(std::move(n));
}

Solid Solid::capsule(double r, double height) {
  requirePositive("capsule", "r", r);
  requirePositive("capsule", "h", height);
  auto n = newNode(SolidKind::Capsule);
  n->params = {r, height};
  return Solid(std::move(n));
}

Solid Solid::mesh(TriMesh m, std::string name) {
  // Refused here, where the mesh still has its file's name; later stages see only an empty box.
  if (!m.empty() && !m.hasArea())
    throw Error(name, "all " + std::to_string(m.triangles.size()) +
                          " triangles are degenerate (zero area): there is no surface to rasterise");
  auto n = newNode(SolidKind::Mesh);
  n->mesh = std::make_shared<const TriMesh>(std::move(m));
  n->name = std::move(name);
  return Solid(std::move(n));
}

Solid Solid::transformed(const Similarity& s) const {
  checkSimilarity(s);
  // Fold nested transforms into one node so specs and evaluation stay flat.
  Similarity combined = s;
  Solid child = *this;
  if (node_->kind == SolidKind::Transform) {
    combined = node_->xf.then(s);
    child = node_->children[0];
  }
  if (detail::isIdentityRotation(combined) && combined.t == Vec3{} && combined.scale == 1) return child;
  auto n = newNode(SolidKind::Transform);
  n->xf = combined;
  n->children = {child};
  return Solid(std::move(n));
}

Solid Solid::translated(const Vec3& t) const { return transformed(Similarity::translation(t)); }
Solid Solid::rotatedDeg(const Vec3& xyz) const {
  if (!isFinite(xyz)) throw Error("rotation", "angles must be finite");
  return transformed(Similarity::rotationDeg(xyz));
}
Solid Solid::scaled(double s) const { return transformed(Similarity::scaling(s)); }

namespace {
// Union and intersection are associative: flatten nested operands into one n-ary node.
void appendOperands(SolidKind kind, const Solid& a, const Solid& b, std::vector<Solid>& out) {
  for (const Solid* s : {&a, &b}) {
    if (s->kind() == kind)
      out.insert(out.end(), s->node().children.begin(), s->node().children.end());
    else
      out.push_back(*s);
  }
}
}  // namespace

Solid operator|(const Solid& a, const Solid& b) {
  auto n = newNode(SolidKind::Union);
  appendOperands(SolidKind::Union, a, b, n->children);
  return Solid(std::move(n));
}
Solid operator&(const Solid& a, const Solid& b) {
  auto n = newNode(SolidKind::Intersection);
  appendOperands(SolidKind::Intersection, a, b, n->children);
  return Solid(std::move(n));
}
Solid operator-(const Solid& a, const Solid& b) {
  auto n = newNode(SolidKind::Difference);
  n->children = {a, b};
  return Solid(std::move(n));
}

SolidKind Solid::kind() const { return node_->kind; }
double Solid::distance(const Vec3& p) const { return distanceOf(*node_, p); }
void Solid::distances(const Vec3* p, size_t count, double* out) const { distancesOf(*node_, p, count, out); }
bool Solid::analytic() const { return analyticOf(*node_); }
BBox Solid::bounds() const { return boundsOf(*node_); }
std::string Solid::describe() const { return describeOf(*node_); }

}  // namespace lm
