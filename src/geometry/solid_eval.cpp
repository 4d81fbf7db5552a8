// Evaluating a Solid's signed distance.
//
// A shallow tree (depth <= kRecursiveDepth) is walked recursively, node by node, as it always was. A
// deeper one -- a union built one operand at a time, a loop subtracting N holes, alternating unions and
// differences -- would overflow the stack that way and cost O(N) per point, so on its first query it is
// compiled once (cached on its root node) into a flat program of n-ary nodes that an interpreter walks
// with explicit stacks:
//   - union: min over the operands, searched through a box tree over their pruning boxes (Node::pruneBox:
//     distance(p) >= distance from p to the box, for p outside it). An operand or subtree farther than the
//     best value so far cannot lower it and is skipped, so a point costs about O(log N) operands, not N;
//   - difference a - b1 - ... - bn: max(a, -b1, ..., -bn) = max(a, -min b_i), the min searched the same
//     way starting from the bound -a (a subtrahend only matters where b_i < -a);
//   - intersection: max over the operands in order.
// Both walks give bit-identical values: min and max are exact and associative, and both keep the first
// operand (in build order) of equal values, as std::min / std::max folds do -- which decides the sign of
// a zero (+0 vs -0). Pruning skips only operands whose lower bound exceeds the best value by more than a
// rounding slack, so a skipped operand can neither win nor tie.
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

#include "levelmorph/error.h"
#include "sdf2d.h"
#include "solid_tree.h"

namespace lm {

using detail::V2;

namespace {

// Deeper trees are compiled. Every recursive walk left in the library stays this shallow.
constexpr int kRecursiveDepth = 32;
// Unions (and subtrahend lists) with fewer operands are folded in order without a box tree.
constexpr uint32_t kMinSearched = 8;
// Operands per box-tree leaf.
constexpr uint32_t kLeafSize = 4;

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

[[noreturn]] void throwMeshLeaf(const std::string& name) {
  throw Error("solid", "the solid has a mesh leaf ('" + name + "') with no closed-form distance; rasterise it instead");
}

// ---------- the recursive walk (shallow trees) ----------

double distanceOf(const Solid::Node& n, const Vec3& p);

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
  switch (n.kind) {
    case SolidKind::Mesh:
      throwMeshLeaf(n.name);
    case SolidKind::Transform:
      return n.xf.scale * distanceOf(n.children[0].node(), n.xf.applyInverse(p));
    case SolidKind::Union:
    case SolidKind::Intersection:
    case SolidKind::Difference:
      return csgDistance(n, p);
    default:
      return detail::primitiveDistance(n, p);
  }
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

// ---------- lower bounds from boxes ----------

double maxAbs(const Vec3& v) { return std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)}); }

// Distance from p to the box when p is outside it; -infinity inside, where the solid's distance may be
// anything down to minus its size. A lower bound of distance(p) for a box with Node::pruneBox's property.
inline double outsideDistance(const BBox& b, const Vec3& p) {
  const double dx = std::max({b.lo.x - p.x, 0.0, p.x - b.hi.x});
  const double dy = std::max({b.lo.y - p.y, 0.0, p.y - b.hi.y});
  const double dz = std::max({b.lo.z - p.z, 0.0, p.z - b.hi.z});
  if (dx == 0 && dy == 0 && dz == 0) return -std::numeric_limits<double>::infinity();
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

}  // namespace

// ---------- the compiled program (deep trees) ----------

struct Solid::Node::Program {
  struct Op {
    const Solid::Node* node = nullptr;
    uint32_t first = 0, count = 0;  // operands: op indices operand[first .. first + count)
    int32_t tree = -1;  // box tree root over the searched operands (union: all; difference: the subtrahends)
  };
  struct TreeNode {
    BBox box;
    double slack = 0;   // rounding allowance for lower bounds against this box
    int32_t left = -1;  // inner node: children left, left + 1 ... stored as two indices
    int32_t right = -1;
    uint32_t begin = 0, end = 0;  // leaf: positions order[begin .. end) of the op's operand list
  };
  std::vector<Op> ops;  // ops[0] is the root
  std::vector<uint32_t> operand;
  std::vector<TreeNode> tree;
  // The searched operands, grouped by box-tree leaf: position in the op's operand list and pruning box,
  // stored here so that the search reads contiguous memory rather than the scattered tree nodes.
  struct Leaf {
    BBox box;
    double slack = 0;
    uint32_t pos = 0;
  };
  std::vector<Leaf> order;
  const Solid::Node* meshLeaf = nullptr;  // the first mesh leaf (depth-first), if any

  explicit Program(const Solid& root);
  double eval(const Vec3& p) const;

 private:
  int32_t build(const Op& op, std::vector<uint32_t>& positions, uint32_t lo, uint32_t hi);
};

namespace {

double slackFor(const BBox& b) { return 1e-9 * std::max(maxAbs(b.lo), maxAbs(b.hi)); }

}  // namespace

Solid::Node::Program::Program(const Solid& root) {
  // Breadth-first over the tree, one op per node occurrence, each op's operands contiguous in `operand`.
  std::vector<const Solid*> todo{&root};
  ops.push_back({});
  std::vector<const Solid*> ands;
  for (size_t i = 0; i < todo.size(); ++i) {
    const Solid::Node& n = todo[i]->node();
    if (n.kind == SolidKind::Mesh && !meshLeaf) meshLeaf = &n;
    ands.clear();
    detail::collectOperands(*todo[i], ands);
    Op& op = ops[i];
    op.node = &n;
    op.first = uint32_t(operand.size());
    op.count = uint32_t(ands.size());
    for (const Solid* c : ands) {
      operand.push_back(uint32_t(ops.size()));
      ops.push_back({});
      todo.push_back(c);
    }
  }
  // The first mesh leaf in depth-first order names the error, as the recursive walk would.
  if (meshLeaf) {
    std::vector<const Solid*> stack{&root};
    while (!stack.empty()) {
      const Solid* s = stack.back();
      stack.pop_back();
      if (s->kind() == SolidKind::Mesh) {
        meshLeaf = &s->node();
        break;
      }
      const auto& ch = s->node().children;
      for (auto it = ch.rbegin(); it != ch.rend(); ++it)
        if (!it->node().analytic) stack.push_back(&*it);
    }
    return;
  }
  std::vector<uint32_t> positions;
  for (Op& op : ops) {
    const bool isUnion = op.node->kind == SolidKind::Union, isDiff = op.node->kind == SolidKind::Difference;
    const uint32_t from = isDiff ? 1 : 0;  // a difference searches its subtrahends
    if (!(isUnion || isDiff) || op.count - from < kMinSearched) continue;
    positions.resize(op.count - from);
    std::iota(positions.begin(), positions.end(), from);
    op.tree = build(op, positions, 0, uint32_t(positions.size()));
  }
}

// Median split on the longest axis of the operands' box centres; O(N log N).
int32_t Solid::Node::Program::build(const Op& op, std::vector<uint32_t>& pos, uint32_t lo, uint32_t hi) {
  auto boxOf = [&](uint32_t k) -> const BBox& { return ops[operand[op.first + k]].node->pruneBox; };
  TreeNode t;
  BBox centres;
  for (uint32_t i = lo; i < hi; ++i) {
    t.box.add(boxOf(pos[i]));
    centres.add(boxOf(pos[i]).center());
  }
  t.slack = slackFor(t.box);
  const int32_t self = int32_t(tree.size());
  tree.push_back(t);
  if (hi - lo <= kLeafSize) {
    // Leaf operands in build order: ties between them resolve as the fold does either way, but a fixed
    // order keeps the visit reproducible.
    std::sort(pos.begin() + lo, pos.begin() + hi);
    tree[size_t(self)].begin = uint32_t(order.size());
    for (uint32_t i = lo; i < hi; ++i) order.push_back({boxOf(pos[i]), slackFor(boxOf(pos[i])), pos[i]});
    tree[size_t(self)].end = uint32_t(order.size());
    return self;
  }
  const Vec3 ext = centres.size();
  const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
  const uint32_t mid = lo + (hi - lo) / 2;
  std::nth_element(pos.begin() + lo, pos.begin() + mid, pos.begin() + hi, [&](uint32_t a, uint32_t b) {
    const double ca = boxOf(a).center()[axis], cb = boxOf(b).center()[axis];
    return ca < cb || (ca == cb && a < b);
  });
  const int32_t l = build(op, pos, lo, mid);
  const int32_t r = build(op, pos, mid, hi);
  tree[size_t(self)].left = l;
  tree[size_t(self)].right = r;
  return self;
}

namespace {

// One node being evaluated.
struct Frame {
  uint32_t op;
  Vec3 p;
  uint32_t k = 0;        // operands done (folds), or the phase (searches)
  double acc = 0;        // value so far
  int64_t accPos = 0;    // operand position of acc in a search (-1: the minuend); ties keep the smallest
  int64_t pending = -1;  // operand position whose value is due back
  size_t stackBase = 0;  // this frame's part of the search stack
};

// Search stack entries: a box-tree node, or (with the top bit) an operand position.
constexpr uint32_t kOperandBit = 0x80000000u;

}  // namespace

double Solid::Node::Program::eval(const Vec3& point) const {
  thread_local std::vector<Frame> frames;
  thread_local std::vector<uint32_t> search;
  const size_t frameBase = frames.size(), searchBase = search.size();  // re-entrant, though nothing re-enters
  frames.push_back({0, point});
  double ret = 0;
  const double inf = std::numeric_limits<double>::infinity();
  while (true) {
    const size_t fi = frames.size() - 1;
    Frame& f = frames[fi];
    const Op& op = ops[f.op];
    const Solid::Node& n = *op.node;
    auto call = [&](uint32_t pos, const Vec3& p) {
      const uint32_t child = operand[op.first + pos];
      frames.push_back({child, p});
    };
    bool done = false;
    switch (n.kind) {
      case SolidKind::Transform:
        if (f.k == 0) {
          f.k = 1;
          call(0, n.xf.applyInverse(f.p));
        } else {
          ret *= n.xf.scale;
          done = true;
        }
        break;
      case SolidKind::Mesh:
        throwMeshLeaf(n.name);  // not reached: the constructor found it and eval() is not called
      case SolidKind::Union:
      case SolidKind::Intersection:
      case SolidKind::Difference: {
        const bool isUnion = n.kind == SolidKind::Union, isDiff = n.kind == SolidKind::Difference;
        if (op.tree < 0) {  // fold in build order
          if (f.k > 0) {
            const double v = isDiff && f.k > 1 ? -ret : ret;
            f.acc = f.k == 1 ? v : isUnion ? std::min(f.acc, v) : std::max(f.acc, v);
          }
          if (f.k == op.count) {
            ret = f.acc;
            done = true;
          } else {
            const uint32_t pos = f.k++;
            call(pos, f.p);
          }
          break;
        }
        // Searched: min over the searched operands, from +inf (union) or from -a (difference).
        if (f.k == 0) {
          if (isDiff) {
            f.k = 1;  // the minuend first
            call(0, f.p);
            break;
          }
          f.acc = inf;
          f.accPos = INT64_MAX;
        } else if (f.k == 1) {
          f.acc = -ret;
          f.accPos = -1;
        }
        if (f.k <= 1) {
          f.k = 2;
          f.stackBase = search.size();
          search.push_back(uint32_t(op.tree));
        }
        if (f.pending >= 0) {
          if (ret < f.acc || (ret == f.acc && f.pending < f.accPos)) {
            f.acc = ret;
            f.accPos = f.pending;
          }
          f.pending = -1;
        }
        const double pmax = maxAbs(f.p);
        bool called = false;
        while (search.size() > f.stackBase && !called) {
          const uint32_t e = search.back();
          search.pop_back();
          if (e & kOperandBit) {
            const Leaf& leaf = order[e & ~kOperandBit];
            if (outsideDistance(leaf.box, f.p) - (leaf.slack + 1e-9 * pmax) > f.acc) continue;
            const uint32_t pos = leaf.pos;
            f.pending = pos;
            called = true;
            call(pos, f.p);
            break;
          }
          const TreeNode& t = tree[e];
          if (outsideDistance(t.box, f.p) - (t.slack + 1e-9 * pmax) > f.acc) continue;
          if (t.left < 0) {
            for (uint32_t i = t.end; i > t.begin; --i) search.push_back((i - 1) | kOperandBit);
          } else {
            // The subtree whose box centre is nearer on top: it usually lowers the bound that prunes the
            // other (the boxes' distances cannot tell them apart when p is inside both).
            const double dl = length2(tree[size_t(t.left)].box.center() - f.p);
            const double dr = length2(tree[size_t(t.right)].box.center() - f.p);
            search.push_back(uint32_t(dl <= dr ? t.right : t.left));
            search.push_back(uint32_t(dl <= dr ? t.left : t.right));
          }
        }
        if (called) break;
        ret = isDiff ? -f.acc : f.acc;
        done = true;
        break;
      }
      default:
        ret = detail::primitiveDistance(n, f.p);
        done = true;
    }
    if (done) {
      frames.pop_back();
      if (frames.size() == frameBase) break;
    }
  }
  search.resize(searchBase);
  return ret;
}

namespace {

const Solid::Node::Program& programOf(const Solid& s) {
  const Solid::Node& n = s.node();
  std::call_once(n.programOnce, [&] { n.program = std::make_shared<const Solid::Node::Program>(s); });
  return *n.program;
}

}  // namespace

double Solid::distance(const Vec3& p) const {
  if (node_->depth <= kRecursiveDepth) return distanceOf(*node_, p);
  const auto& prog = programOf(*this);
  if (prog.meshLeaf) throwMeshLeaf(prog.meshLeaf->name);
  return prog.eval(p);
}

void Solid::distances(const Vec3* p, size_t count, double* out) const {
  if (node_->depth <= kRecursiveDepth) return distancesOf(*node_, p, count, out);
  const auto& prog = programOf(*this);
  if (prog.meshLeaf) throwMeshLeaf(prog.meshLeaf->name);
  for (size_t i = 0; i < count; ++i) out[i] = prog.eval(p[i]);
}

double detail::primitiveDistance(const Solid::Node& n, const Vec3& p) {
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
    default:
      throw Error("solid", "not a primitive");  // callers dispatch the other kinds themselves
  }
}

}  // namespace lm
