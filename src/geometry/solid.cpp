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
#include "solid_tree.h"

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

// The range of sizes and coordinates levelmorph models (world units; in metres, a nanometre to a
// million kilometres). Beyond it the lattice's arithmetic and the 32-bit output formats lose the shape:
// a sphere of r = 1e-300 got a voxel OpenVDB cannot represent ("Non-zero scale values required"), one
// at x = 1e15 samples coarser than its radius.
constexpr double kMinSize = 1e-9, kMaxSize = 1e9, kMaxCoordinate = 1e9;

std::string rangeText() {
  return "sizes must lie between " + formatNumber(kMinSize) + " and " + formatNumber(kMaxSize) + " world units";
}

void requirePositive(const char* primitive, const char* key, double v) {
  if (!(v > 0) || !std::isfinite(v))
    throw Error(primitive,
                std::string("parameter '") + key + "' must be a positive finite number (got " + formatNumber(v) + ")");
  if (v < kMinSize || v > kMaxSize)
    throw Error(primitive,
                std::string("parameter '") + key + "' = " + formatNumber(v) + " is out of range: " + rangeText());
}

// A box of a primitive in its own frame (tight).
BBox primitiveBounds(const Solid::Node& n) {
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
    default:
      return {};
  }
}

BBox transformedBox(const BBox& c, const Similarity& xf) {
  if (c.empty()) return c;
  BBox b;
  for (int k = 0; k < 8; ++k)
    b.add(xf.apply({k & 1 ? c.hi.x : c.lo.x, k & 2 ? c.hi.y : c.lo.y, k & 4 ? c.hi.z : c.lo.z}));
  return b;
}

double volumeOf(const BBox& b) {
  const Vec3 s = b.size();
  return s.x * s.y * s.z;
}

// Depth, analytic flag, bounds and pruning box of a new node, from its children's (O(1): no walk).
void finish(Solid::Node& n) {
  for (const auto& c : n.children) {
    n.depth = std::max(n.depth, c.node().depth + 1);
    n.analytic = n.analytic && c.node().analytic;
  }
  switch (n.kind) {
    case SolidKind::Mesh:
      n.analytic = false;
      n.box = n.mesh ? n.mesh->bounds() : BBox{};
      n.pruneBox = n.box;
      return;
    case SolidKind::Union:
      for (const auto& c : n.children) {
        n.box.add(c.node().box);
        n.pruneBox.add(c.node().pruneBox);  // min of the operands >= distance to the box around theirs
      }
      return;
    case SolidKind::Intersection: {
      const BBox& a = n.children[0].node().box;
      const BBox& b = n.children[1].node().box;
      if (!a.empty() && !b.empty()) {
        n.box = BBox{vmax(a.lo, b.lo), vmin(a.hi, b.hi)};
        if (n.box.empty()) n.box = BBox{};
      }
      // max of the operands >= either operand's bound; not the boxes' intersection (for a point beyond
      // a corner of it, max(a, b) can be smaller than the distance to that corner). The smaller prunes more.
      const BBox& pa = n.children[0].node().pruneBox;
      const BBox& pb = n.children[1].node().pruneBox;
      n.pruneBox = volumeOf(pb) < volumeOf(pa) ? pb : pa;
      return;
    }
    case SolidKind::Difference:
      n.box = n.children[0].node().box;
      n.pruneBox = n.children[0].node().pruneBox;  // max(a, -b) >= a
      return;
    case SolidKind::Transform:
      n.box = transformedBox(n.children[0].node().box, n.xf);
      n.pruneBox = transformedBox(n.children[0].node().pruneBox, n.xf);
      return;
    default:  // primitives: exact distance >= distance to any box containing the solid
      n.box = primitiveBounds(n);
      n.pruneBox = n.box;
  }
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

// Iterative (a union of 100k operands is a chain that deep): a stack of nodes still to print and of
// text to append after them.
std::string describeOf(const Solid& root) {
  struct Task {
    const Solid* solid;  // null: append `text`
    std::string text;
  };
  std::string out;
  std::vector<Task> todo;
  todo.push_back({&root, {}});
  std::vector<const Solid*> operands;
  while (!todo.empty()) {
    Task t = std::move(todo.back());
    todo.pop_back();
    if (!t.solid) {
      out += t.text;
      continue;
    }
    const Solid::Node& n = t.solid->node();
    if (isPrimitive(n.kind)) {
      out += primitiveSpec(n);
      continue;
    }
    switch (n.kind) {
      case SolidKind::Mesh:
        out += "mesh(" + n.name + ")";
        break;
      case SolidKind::Transform: {
        const Solid::Node& c = n.children[0].node();
        std::string place = placementSpec(n.xf);
        if (isPrimitive(c.kind)) {
          out += place.empty() ? primitiveSpec(c) : primitiveSpec(c) + "," + place;
          break;
        }
        out += "transform(";
        todo.push_back({nullptr, (place.empty() ? "" : ", " + place) + ")"});
        todo.push_back({&n.children[0], {}});
        break;
      }
      default: {
        // Unions and intersections print n-ary (as they were flattened when built); a difference prints
        // its two operands.
        operands.clear();
        if (n.kind == SolidKind::Difference)
          operands = {&n.children[0], &n.children[1]};
        else
          detail::collectOperands(*t.solid, operands);
        out += std::string(kindName(n.kind)) + "(";
        todo.push_back({nullptr, ")"});
        for (size_t c = operands.size(); c-- > 0;) {
          todo.push_back({operands[c], {}});
          if (c) todo.push_back({nullptr, ", "});
        }
      }
    }
  }
  return out;
}

void checkSimilarity(const Similarity& s) {
  if (!(s.scale > 0) || !std::isfinite(s.scale))
    throw Error("transform", "scale must be a positive finite number (got " + formatNumber(s.scale) + ")");
  if (s.scale < kMinSize || s.scale > kMaxSize)
    throw Error("transform", "scale = " + formatNumber(s.scale) + " is out of range: it must lie between " +
                                 formatNumber(kMinSize) + " and " + formatNumber(kMaxSize));
  if (!isFinite(s.t)) throw Error("transform", "translation must be finite");
  if (std::max({std::fabs(s.t.x), std::fabs(s.t.y), std::fabs(s.t.z)}) > kMaxCoordinate)
    throw Error("transform", "translation (at=) " + formatNumber(s.t.x) + "," + formatNumber(s.t.y) + "," +
                                 formatNumber(s.t.z) + " is out of range: coordinates must lie within +-" +
                                 formatNumber(kMaxCoordinate));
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

// Releases a node's subtree without recursion: freeing a chain of 100k nodes through the children's
// destructors, each releasing the next, overflows the stack. Children held only by the dying nodes are
// detached first and freed one at a time.
struct Solid::NodeRelease {
  void operator()(Solid::Node* n) const {
    std::vector<std::shared_ptr<const Node>> pending;
    for (Solid& c : n->children) pending.push_back(std::move(c.node_));
    delete n;
    while (!pending.empty()) {
      std::shared_ptr<const Node> p = std::move(pending.back());
      pending.pop_back();
      // The only owner: no one else can reach the node, so taking its children is safe.
      if (p.use_count() == 1)
        for (Solid& c : const_cast<Node*>(p.get())->children) pending.push_back(std::move(c.node_));
    }  // p released here, childless
  }
};

std::shared_ptr<Solid::Node> Solid::newNode(SolidKind kind) {
  std::shared_ptr<Node> n(new Node, NodeRelease{});
  n->kind = kind;
  return n;
}

Solid Solid::make(std::shared_ptr<Node> n) {
  finish(*n);
  return Solid(std::move(n));
}

Solid Solid::sphere(double r) {
  requirePositive("sphere", "r", r);
  auto n = newNode(SolidKind::Sphere);
  n->params = {r};
  return make(std::move(n));
}

Solid Solid::box(const Vec3& size) {
  const std::string got = formatNumber(size.x) + "," + formatNumber(size.y) + "," + formatNumber(size.z);
  for (int a = 0; a < 3; ++a) {
    if (!(size[a] > 0) || !std::isfinite(size[a]))
      throw Error("box", "parameter 'size' must be positive finite numbers (got " + got + ")");
    if (size[a] < kMinSize || size[a] > kMaxSize)
      throw Error("box", "parameter 'size' = " + got + " is out of range: " + rangeText());
  }
  auto n = newNode(SolidKind::Box);
  n->params = {size.x, size.y, size.z};
  return make(std::move(n));
}

Solid Solid::cylinder(double r, double height) {
  requirePositive("cylinder", "r", r);
  requirePositive("cylinder", "h", height);
  auto n = newNode(SolidKind::Cylinder);
  n->params = {r, height};
  return make(std::move(n));
}

Solid Solid::cone(double r, double height) {
  requirePositive("cone", "r", r);
  requirePositive("cone", "h", height);
  auto n = newNode(SolidKind::Cone);
  n->params = {r, height};
  return make(std::move(n));
}

Solid Solid::torus(double major, double minor) {
  requirePositive("torus", "R", major);
  requirePositive("torus", "r", minor);
  if (!(minor < major))
    throw Error("torus", "parameter 'r' (minor radius, " + formatNumber(minor) +
                             ") must be smaller than 'R' (major radius, " + formatNumber(major) + ")");
  auto n = newNode(SolidKind::Torus);
  n->params = {major, minor};
  return make(std::move(n));
}

Solid Solid::prism(double side, double height) {
  requirePositive("prism", "side", side);
  requirePositive("prism", "h", height);
  auto n = newNode(SolidKind::Prism);
  n->params = {side, height};
  return make(std::move(n));
}

Solid Solid::capsule(double r, double height) {
  requirePositive("capsule", "r", r);
  requirePositive("capsule", "h", height);
  auto n = newNode(SolidKind::Capsule);
  n->params = {r, height};
  return make(std::move(n));
}

Solid Solid::mesh(TriMesh m, std::string name) {
  // Refused here, where the mesh still has its file's name; later stages see only an empty box.
  if (!m.empty() && !m.hasArea())
    throw Error(name, "all " + std::to_string(m.triangles.size()) +
                          " triangles are degenerate (zero area): there is no surface to rasterise");
  auto n = newNode(SolidKind::Mesh);
  n->mesh = std::make_shared<const TriMesh>(std::move(m));
  n->name = std::move(name);
  return make(std::move(n));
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
  return make(std::move(n));
}

Solid Solid::translated(const Vec3& t) const { return transformed(Similarity::translation(t)); }
Solid Solid::rotatedDeg(const Vec3& xyz) const {
  if (!isFinite(xyz)) throw Error("rotation", "angles must be finite");
  return transformed(Similarity::rotationDeg(xyz));
}
Solid Solid::scaled(double s) const { return transformed(Similarity::scaling(s)); }

// Binary nodes: O(1) per operator, whatever the operands hold (copying a flattened operand list made
// a union built one operand at a time quadratic). Walks see chains as n-ary nodes (collectOperands).
Solid operator|(const Solid& a, const Solid& b) {
  auto n = Solid::newNode(SolidKind::Union);
  n->children = {a, b};
  return Solid::make(std::move(n));
}
Solid operator&(const Solid& a, const Solid& b) {
  auto n = Solid::newNode(SolidKind::Intersection);
  n->children = {a, b};
  return Solid::make(std::move(n));
}
Solid operator-(const Solid& a, const Solid& b) {
  auto n = Solid::newNode(SolidKind::Difference);
  n->children = {a, b};
  return Solid::make(std::move(n));
}

void detail::collectOperands(const Solid& s, std::vector<const Solid*>& out) {
  const Solid::Node& n = s.node();
  switch (n.kind) {
    case SolidKind::Union:
    case SolidKind::Intersection: {
      std::vector<const Solid*> stack{&s};
      while (!stack.empty()) {
        const Solid* x = stack.back();
        stack.pop_back();
        if (x->kind() != n.kind) {
          out.push_back(x);
          continue;
        }
        const auto& ch = x->node().children;
        for (auto it = ch.rbegin(); it != ch.rend(); ++it) stack.push_back(&*it);
      }
      return;
    }
    case SolidKind::Difference: {
      const size_t first = out.size();
      const Solid* x = &s;
      for (; x->kind() == SolidKind::Difference; x = &x->node().children[0]) out.push_back(&x->node().children[1]);
      out.push_back(x);
      std::reverse(out.begin() + std::ptrdiff_t(first), out.end());
      return;
    }
    default:
      for (const auto& c : n.children) out.push_back(&c);
  }
}

SolidKind Solid::kind() const { return node_->kind; }
bool Solid::analytic() const { return node_->analytic; }
BBox Solid::bounds() const { return node_->box; }
std::string Solid::describe() const { return describeOf(*this); }
std::vector<Solid> Solid::operands() const {
  std::vector<const Solid*> ops;
  detail::collectOperands(*this, ops);
  std::vector<Solid> out;
  out.reserve(ops.size());
  for (const Solid* o : ops) out.push_back(*o);
  return out;
}

}  // namespace lm
