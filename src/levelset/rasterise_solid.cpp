// Solids to narrow-band SDF grids.
//
// Analytic trees: the distance at a block's centre classifies the block. Solid distances (primitives,
// similarity transforms, min/max CSG) are 1-Lipschitz, so if |d(centre)| > background + half-diagonal
// every sample of the block has the centre's sign and |d| > background: the block is a tile whose value
// is exactly what its clamped samples would hold. The remaining blocks become leaves and all their 512
// samples are evaluated, clamped to [-background, background]; compact() then drops leaves that turned
// out to lie wholly beyond the band.
//
// Trees with Mesh leaves: each maximal analytic subtree and each mesh leaf (with the transforms above
// it applied to its vertices) is rasterised onto the same lattice, and the grids are combined with
// the same min / max / max(a, -b) operators. Clamping commutes with these operators, so the result
// equals the clamped analytic combination.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "levelmorph/error.h"
#include "levelmorph/rasterise.h"

namespace lm {

namespace {

SdfGrid emptyLike(const SdfGrid& g) { return SdfGrid(g.origin(), g.voxelSize(), g.blockDims(), g.bandwidth()); }

void report(const ProgressFn& progress, double f) {
  if (progress) progress("rasterise", std::clamp(f, 0.0, 1.0));
}

void rasteriseAnalytic(const Solid& solid, SdfGrid& g, const ProgressFn& progress) {
  const double h = g.voxelSize();
  const double bg = double(g.background());
  const double half = 0.5 * (kBlockDim - 1);
  // Half-diagonal of a block's sample cube, plus a hair of slack for rounding in the centre's distance.
  const double reach = bg + half * std::sqrt(3.0) * h * (1 + 1e-9) + 1e-12;
  const int64_t nb = int64_t(g.blockCount());

  std::vector<int8_t> cls(static_cast<size_t>(nb));  // 0 leaf candidate, 1 inside tile, 2 outside tile
#pragma omp parallel for schedule(static)
  for (int64_t b = 0; b < nb; ++b) {
    const Coord c = g.blockCoord(b);
    const Vec3 centre = g.worldOf(Vec3{c.i * kBlockDim + half, c.j * kBlockDim + half, c.k * kBlockDim + half});
    const double d = solid.distance(centre);
    cls[size_t(b)] = std::fabs(d) <= reach ? 0 : (d < 0 ? 1 : 2);
  }
  report(progress, 0.05);

  std::vector<int64_t> leaves;
  for (int64_t b = 0; b < nb; ++b) {
    if (cls[size_t(b)] == 0)
      leaves.push_back(b);
    else
      g.setTile(g.blockCoord(b), cls[size_t(b)] == 1);
  }
  g.setLeaves(leaves);

  // Fill the leaves in chunks so progress is reported from the calling thread between parallel loops.
  const int64_t nl = int64_t(leaves.size());
  // Few, large chunks: every parallel loop ends in a barrier, which is costly on a loaded machine.
  const int64_t chunk = std::max<int64_t>(2048, nl / 16);
  for (int64_t begin = 0; begin < nl; begin += chunk) {
    const int64_t end = std::min(nl, begin + chunk);
#pragma omp parallel for schedule(dynamic, 4)
    for (int64_t s = begin; s < end; ++s) {
      float* v = g.leaf(int32_t(s)).v;
      const Coord b = g.leafBlock(int32_t(s));
      const Coord base{b.i * kBlockDim, b.j * kBlockDim, b.k * kBlockDim};
      for (int z = 0; z < kBlockDim; ++z)
        for (int y = 0; y < kBlockDim; ++y)
          for (int x = 0; x < kBlockDim; ++x) {
            const double d = solid.distance(g.worldOf(base + Coord{x, y, z}));
            v[localIndex(x, y, z)] = float(std::clamp(d, -bg, bg));
          }
    }
    report(progress, 0.05 + 0.95 * double(end) / double(nl));
  }
  g.compact();
}

// The operands a non-analytic CSG node combines on the grid, in order: a union's or intersection's
// operands with nested ones of its kind expanded (Solid::operands); a difference's minuend and
// subtrahends, expanding the chain only through non-analytic minuends (an analytic one is one part).
std::vector<Solid> gridOperands(const Solid& s) {
  if (s.kind() != SolidKind::Difference) return s.operands();
  std::vector<Solid> out;
  const Solid* x = &s;
  for (; x->kind() == SolidKind::Difference && !x->analytic(); x = &x->node().children[0])
    out.push_back(x->node().children[1]);
  out.push_back(*x);
  std::reverse(out.begin(), out.end());
  return out;
}

// Analytic subtrees plus mesh leaves (the parts rasterised on their own) in a non-analytic tree.
int partCount(const Solid& s) {
  if (s.analytic() || s.kind() == SolidKind::Mesh) return 1;
  if (s.kind() == SolidKind::Transform) return partCount(s.node().children[0]);
  int n = 0;
  for (const auto& c : gridOperands(s)) n += partCount(c);
  return n;
}

struct TreeContext {
  const SdfGrid& lattice;
  const ProgressFn& progress;
  int parts;
  int done = 0;
};

// Rasterises `s` placed by `xf` (world = xf(local)) onto a fresh copy of the lattice.
SdfGrid rasteriseTree(const Solid& s, const Similarity& xf, bool hasXf, TreeContext& ctx) {
  const Solid::Node& n = s.node();
  auto subProgress = [&ctx](std::string_view, double f) {
    report(ctx.progress, (ctx.done + std::clamp(f, 0.0, 1.0)) / ctx.parts);
  };
  ProgressFn sub;
  if (ctx.progress) sub = subProgress;

  if (s.analytic()) {
    SdfGrid g = emptyLike(ctx.lattice);
    rasteriseAnalytic(hasXf ? s.transformed(xf) : s, g, sub);
    ++ctx.done;
    return g;
  }
  switch (n.kind) {
    case SolidKind::Mesh: {
      SdfGrid g = emptyLike(ctx.lattice);
      if (hasXf) {
        TriMesh m = *n.mesh;
        for (auto& v : m.vertices) v = xf.apply(v);
        rasteriseMesh(m, g, sub);
      } else {
        rasteriseMesh(*n.mesh, g, sub);
      }
      ++ctx.done;
      return g;
    }
    case SolidKind::Transform:
      return rasteriseTree(n.children[0], hasXf ? n.xf.then(xf) : n.xf, true, ctx);
    case SolidKind::Union:
    case SolidKind::Intersection:
    case SolidKind::Difference: {
      // Chains as n-ary nodes: the recursion goes one level per change of kind, not per operand.
      const GridCsg op = n.kind == SolidKind::Union          ? GridCsg::Union
                         : n.kind == SolidKind::Intersection ? GridCsg::Intersect
                                                             : GridCsg::Subtract;
      const std::vector<Solid> ops = gridOperands(s);
      SdfGrid g = rasteriseTree(ops[0], xf, hasXf, ctx);
      for (size_t c = 1; c < ops.size(); ++c) combine(g, rasteriseTree(ops[c], xf, hasXf, ctx), op);
      return g;
    }
    default:
      throw Error("solid", "unexpected node in a non-analytic tree");  // primitives are analytic
  }
}

}  // namespace

void combine(SdfGrid& a, const SdfGrid& b, GridCsg op) {
  if (!(a.origin() == b.origin()) || a.voxelSize() != b.voxelSize() || a.blockDims() != b.blockDims() ||
      a.bandwidth() != b.bandwidth())
    throw Error("grid CSG", "the two grids are on different lattices (origin, voxel size, extent or bandwidth differ)");
  const float bg = a.background();
  auto tileValue = [bg](int32_t slot) { return slot == SdfGrid::kInsideTile ? -bg : bg; };
  auto f = [op](float x, float y) {
    switch (op) {
      case GridCsg::Union:
        return std::min(x, y);
      case GridCsg::Intersect:
        return std::max(x, y);
      default:
        return std::max(x, -y);
    }
  };

  const int64_t nb = int64_t(a.blockCount());
  std::vector<int64_t> leaves;
  for (int64_t lin = 0; lin < nb; ++lin) {
    const int32_t sa = a.slotLinear(lin), sb = b.slotLinear(lin);
    if (sa < 0 && sb < 0)
      a.setTile(a.blockCoord(lin), f(tileValue(sa), tileValue(sb)) < 0);
    else
      leaves.push_back(lin);
  }
  a.setLeaves(leaves);  // a's leaves keep their values; the others start as a's tile value

  const int64_t nl = int64_t(leaves.size());
#pragma omp parallel for schedule(static)
  for (int64_t s = 0; s < nl; ++s) {
    float* v = a.leaf(int32_t(s)).v;
    const int32_t sb = b.slotLinear(a.leafLinear(int32_t(s)));
    if (sb >= 0) {
      const float* w = b.leaf(sb).v;
      for (int n = 0; n < kBlockVoxels; ++n) v[n] = f(v[n], w[n]);
    } else {
      const float w = tileValue(sb);
      for (int n = 0; n < kBlockVoxels; ++n) v[n] = f(v[n], w);
    }
  }
  a.compact();
}

void rasteriseSolid(const Solid& solid, SdfGrid& lattice, const ProgressFn& progress) {
  if (solid.analytic()) {
    rasteriseAnalytic(solid, lattice, progress);
  } else {
    TreeContext ctx{lattice, progress, partCount(solid)};
    lattice = rasteriseTree(solid, Similarity{}, false, ctx);
  }
  report(progress, 1.0);
}

SdfGrid rasterise(const Solid& solid, const LatticeOptions& opt, const ProgressFn& progress) {
  SdfGrid g = makeLattice(solid.bounds(), opt);
  rasteriseSolid(solid, g, progress);
  return g;
}

}  // namespace lm
