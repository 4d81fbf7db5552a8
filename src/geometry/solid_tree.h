// Private to the analytic solid layer: walking a Solid tree without recursion along its chains.
#pragma once
#include <vector>

#include "levelmorph/solid.h"

namespace lm::detail {

// The operands of `s` with nested nodes of its kind expanded, in build order, so that a chain of any
// length is one n-ary node: a union's or an intersection's operands (nested unions inside a union, but
// not unions under a transform or a difference); a difference chain ((a - b) - c) gives {a, b, c}: the
// minuend, then the subtrahends. A transform gives its child; a leaf nothing. Iterative: any depth.
// The pointers point into the tree, which is immutable and kept alive by `s`.
void collectOperands(const Solid& s, std::vector<const Solid*>& out);

// The signed distance of a primitive leaf (Sphere .. Capsule) at a point in its own frame.
double primitiveDistance(const Solid::Node& n, const Vec3& p);

}  // namespace lm::detail
