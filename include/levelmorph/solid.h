// Solid: a cheap value type for analytic solids, their rigid transforms and CSG.
// A Solid is an immutable tree of plain data nodes (never an opaque closure), so it can be bounded,
// printed as a spec, and reproduced. Operators read the same in C++, Lua and Python:
//   a | b  union,  a & b  intersection,  a - b  difference.
// distance() is the signed distance, negative inside. It is exact for primitives and under
// translate/rotate/uniform scale. After CSG it is the min/max combination, which is exact outside a
// union and everywhere a conservative bound (|d| <= true distance); re-initialisation makes it exact.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "levelmorph/trimesh.h"
#include "levelmorph/vec.h"

namespace lm {

enum class SolidKind {
  Sphere,
  Box,
  Cylinder,
  Cone,
  Torus,
  Prism,
  Capsule,
  Mesh,
  Union,
  Intersection,
  Difference,
  Transform
};

// Rigid motion plus uniform scale: x_world = scale * R * x_local + t.
struct Similarity {
  double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major rotation
  Vec3 t{};
  double scale = 1.0;
  Vec3 apply(const Vec3& p) const;
  Vec3 applyInverse(const Vec3& p) const;
  Similarity then(const Similarity& outer) const;  // outer o this
  static Similarity translation(const Vec3& t);
  // Rotation by Euler angles in degrees, applied about x, then y, then z (extrinsic).
  static Similarity rotationDeg(const Vec3& xyz);
  static Similarity scaling(double s);
};

class Solid {
 public:
  // Primitives, centred on the origin, axis along z where they have one. Dimensions in world units.
  static Solid sphere(double r);
  static Solid box(const Vec3& size);  // full side lengths
  static Solid cube(double side) { return box({side, side, side}); }
  static Solid cylinder(double r, double height);
  static Solid cone(double r, double height);      // base radius r at z = -h/2, apex at z = +h/2
  static Solid torus(double major, double minor);  // in the xy plane
  static Solid prism(double side, double height);  // equilateral triangle (a vertex towards +x) extruded along z
  static Solid capsule(double r, double height);   // segment of length height along z, radius r
  // A triangle mesh leaf. It has no closed-form distance; rasterise() handles it on the grid. Throws
  // lm::Error(name, ...) when every triangle has zero area.
  static Solid mesh(TriMesh m, std::string name = "mesh");

  Solid translated(const Vec3& t) const;
  Solid rotatedDeg(const Vec3& xyz) const;
  Solid scaled(double s) const;
  Solid transformed(const Similarity& s) const;

  friend Solid operator|(const Solid& a, const Solid& b);
  friend Solid operator&(const Solid& a, const Solid& b);
  friend Solid operator-(const Solid& a, const Solid& b);

  SolidKind kind() const;
  // Signed distance at a world point. Throws lm::Error if the tree holds a Mesh leaf (see analytic()).
  double distance(const Vec3& p) const;
  // distance() at `count` points at once (the same values): the tree is walked once per batch instead
  // of once per point, and the primitives' loops vectorise. Throws as distance() does.
  void distances(const Vec3* p, size_t count, double* out) const;
  // True when the whole tree has closed-form distance (no Mesh leaves).
  bool analytic() const;
  // A box that contains the solid (tight for primitives).
  BBox bounds() const;
  // A one-line description, e.g. "sphere:r=0.5" or "union(sphere:r=0.5, box:size=0.8,0.8,0.8)".
  std::string describe() const;

  struct Node;
  const Node& node() const { return *node_; }

 private:
  explicit Solid(std::shared_ptr<const Node> n) : node_(std::move(n)) {}
  std::shared_ptr<const Node> node_;
};

struct Solid::Node {
  SolidKind kind;
  std::vector<double> params;   // primitive dimensions, in the order of the factory's arguments
  std::vector<Solid> children;  // CSG operands, or the one transformed child
  Similarity xf;                // for Transform
  std::shared_ptr<const TriMesh> mesh;
  std::string name;
};

// Parses a primitive spec such as "sphere:r=0.5", "box:size=0.8", "box:size=0.8,0.4,0.2",
// "cylinder:r=0.3,h=1", "cone:r=0.5,h=1", "torus:R=0.4,r=0.1", "prism:side=0.5,h=1", "capsule:r=0.2,h=0.6",
// with optional placement keys "at=x,y,z", "rot=rx,ry,rz" (degrees), "scale=s".
// Throws lm::Error naming the spec and the bad key. Returns false-y via exception only.
Solid parseSolidSpec(const std::string& spec);
// True when `text` looks like a primitive spec, not a file path: a known name followed by ':', or any word
// followed by ':' and key=... ("blob:r=1", which parseSolidSpec refuses as an unknown primitive).
bool isSolidSpec(const std::string& text);

}  // namespace lm
