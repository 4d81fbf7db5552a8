// OpenVDB export/import. SdfGrid blocks and OpenVDB leaves are both 8^3 and aligned (block b covers
// index [8b, 8b+8) in both), so leaves copy one to one and tiles map to level-1 tiles.
#include <openvdb/openvdb.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <vector>

#include "../io_detail.h"
#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "vdb_module.h"

namespace lm {

namespace {

using VdbLeaf = openvdb::FloatTree::LeafNodeType;
static_assert(VdbLeaf::DIM == kBlockDim, "SdfGrid blocks must match OpenVDB leaves");

// Written with every export so that importing our own file gives back the identical lattice
// (the active bounding box alone cannot recover the padding blocks or the exact origin).
constexpr const char* kMetaOrigin = "levelmorph_origin";        // Vec3d, world position of index (0,0,0)
constexpr const char* kMetaBlocks = "levelmorph_blocks";        // Vec3i, domain size in blocks
constexpr const char* kMetaBandwidth = "levelmorph_bandwidth";  // float, half-width in voxels
constexpr const char* kMetaVoxel = "levelmorph_voxel_size";     // double

// As SdfGrid::covering: more blocks than this along one axis is not a narrow band worth importing.
constexpr int32_t kMaxBlocksPerAxis = 1 << 20;

void initOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

openvdb::Coord toVdb(const Coord& c) { return {c.i, c.j, c.k}; }
Coord blockOrigin(const Coord& b) { return {b.i * kBlockDim, b.j * kBlockDim, b.k * kBlockDim}; }

std::string oneLine(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

// ---------------------------------------------------------------------------------------------- export

void copyLeavesOut(const SdfGrid& g, openvdb::FloatGrid::Accessor& acc) {
  for (int32_t s = 0; s < int32_t(g.leafCount()); ++s) {
    VdbLeaf* leaf = acc.touchLeaf(toVdb(blockOrigin(g.leafBlock(s))));
    const float* v = g.leaf(s).v;
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int x = 0; x < kBlockDim; ++x)  // OpenVDB leaves are z fastest, SdfGrid blocks x fastest
          leaf->setValueOn(VdbLeaf::coordToOffset(openvdb::Coord(x, y, z)), v[localIndex(x, y, z)]);
  }
}

// Inside tiles keep their sign as inactive -background tiles; Outside tiles are the tree background.
void copyInsideTilesOut(const SdfGrid& g, openvdb::FloatGrid::Accessor& acc) {
  for (int64_t b = 0; b < int64_t(g.blockCount()); ++b)
    if (g.slotLinear(b) == SdfGrid::kInsideTile)
      acc.addTile(/*level: 8^3 tiles*/ 1, toVdb(blockOrigin(g.blockCoord(b))), -g.background(), false);
}

openvdb::FloatGrid::Ptr exportGrid(const SdfGrid& g, const std::string& name) {
  auto vg = openvdb::FloatGrid::create(g.background());
  auto xf = openvdb::math::Transform::createLinearTransform(g.voxelSize());
  xf->postTranslate(openvdb::Vec3d(g.origin().x, g.origin().y, g.origin().z));
  vg->setTransform(xf);
  vg->setGridClass(openvdb::GRID_LEVEL_SET);
  vg->setName(name);
  vg->insertMeta(kMetaOrigin, openvdb::Vec3DMetadata(openvdb::Vec3d(g.origin().x, g.origin().y, g.origin().z)));
  const Coord& nb = g.blockDims();
  vg->insertMeta(kMetaBlocks, openvdb::Vec3IMetadata(openvdb::Vec3i(nb.i, nb.j, nb.k)));
  vg->insertMeta(kMetaBandwidth, openvdb::FloatMetadata(g.bandwidth()));
  vg->insertMeta(kMetaVoxel, openvdb::DoubleMetadata(g.voxelSize()));
  auto acc = vg->getAccessor();
  copyLeavesOut(g, acc);
  copyInsideTilesOut(g, acc);
  return vg;
}

// openvdb::io::File::write opens its own stream and never checks it, so a full disk left a truncated
// file that was reported written. File::write is Archive's stream writer on a seekable stream; calling
// that on writeStreamAtomically's stream writes the same bytes and lets the flush and close be checked.
class CheckedArchive : public openvdb::io::Archive {
 public:
  void writeTo(std::ostream& out, const openvdb::GridCPtrVec& grids) const {
    Archive::write(out, grids, /*seekable=*/true);
  }
};

// ---------------------------------------------------------------------------------------------- import

// The SdfGrid lattice to build, in OpenVDB index space: block (0,0,0) starts at index `lo`.
struct Lattice {
  openvdb::Coord lo;
  Coord blocks;
  Vec3 origin;
  double h = 0;
  float bandwidth = 0;
};

openvdb::FloatGrid::Ptr pickGrid(openvdb::io::File& file, const std::string& path, const std::string& gridName) {
  std::string names;
  const openvdb::GridPtrVecPtr metas = file.readAllGridMetadata();
  for (const auto& meta : *metas) {
    names += (names.empty() ? "" : ", ") + meta->getName();
    if (!gridName.empty() && meta->getName() != gridName) continue;
    if (meta->isType<openvdb::FloatGrid>())
      return openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid(meta->getName()));
    if (!gridName.empty())
      throw Error(path, "grid '" + gridName + "' holds " + meta->valueType() + " values, not a float level set");
  }
  if (!gridName.empty()) throw Error(path, "no grid named '" + gridName + "' (grids: " + names + ")");
  throw Error(path, "no float grid in file" + (names.empty() ? std::string() : " (grids: " + names + ")"));
}

// Returns the voxel size; rejects transforms an axis-aligned cubic lattice cannot represent.
double checkTransform(const openvdb::math::Transform& xf, const std::string& path) {
  if (!xf.isLinear()) throw Error(path, "grid transform is not linear");
  const openvdb::Vec3d vs = xf.voxelSize();
  const double h = vs[0];
  if (!(h > 0) || !std::isfinite(h)) throw Error(path, "voxel size must be positive");
  const openvdb::Vec3d o = xf.indexToWorld(openvdb::Vec3d(0, 0, 0));
  for (int a = 0; a < 3; ++a) {
    openvdb::Vec3d e(0, 0, 0);
    e[a] = 1;
    const openvdb::Vec3d step = xf.indexToWorld(e) - o;
    for (int c = 0; c < 3; ++c)
      if (std::fabs(step[c] - (c == a ? h : 0.0)) > 1e-9 * h)
        throw Error(path, "voxels must be axis-aligned cubes (voxel size " + std::to_string(vs[0]) + " x " +
                              std::to_string(vs[1]) + " x " + std::to_string(vs[2]) + ")");
  }
  return h;
}

// The lattice recorded by writeVdb, if present and still consistent with the file's contents.
bool latticeFromMetadata(const openvdb::FloatGrid& vg, double h, Lattice& out) {
  auto origin = vg.getMetadata<openvdb::Vec3DMetadata>(kMetaOrigin);
  auto blocks = vg.getMetadata<openvdb::Vec3IMetadata>(kMetaBlocks);
  auto band = vg.getMetadata<openvdb::FloatMetadata>(kMetaBandwidth);
  auto voxel = vg.getMetadata<openvdb::DoubleMetadata>(kMetaVoxel);
  if (!origin || !blocks || !band || !voxel || voxel->value() != h) return false;
  const openvdb::Vec3i nb = blocks->value();
  for (int a = 0; a < 3; ++a)
    if (nb[a] <= 0 || nb[a] > kMaxBlocksPerAxis) return false;
  if (float(double(band->value()) * h) != vg.background()) return false;
  const openvdb::CoordBBox domain(openvdb::Coord(0),
                                  openvdb::Coord(nb[0] * kBlockDim - 1, nb[1] * kBlockDim - 1, nb[2] * kBlockDim - 1));
  openvdb::CoordBBox leaves;
  vg.tree().evalLeafBoundingBox(leaves);
  if (!leaves.empty() && !domain.isInside(leaves)) return false;  // edited since we wrote it
  const openvdb::Vec3d o = origin->value(), t = vg.transform().indexToWorld(openvdb::Vec3d(0, 0, 0));
  if ((o - t).length() > 1e-9 * h) return false;
  out = {openvdb::Coord(0), {nb[0], nb[1], nb[2]}, {o[0], o[1], o[2]}, h, band->value()};
  return true;
}

// Floor division by the block size, so the lattice starts on an OpenVDB leaf boundary.
int64_t floorToBlock(int64_t v) { return (v >= 0 ? v : v - (kBlockDim - 1)) / kBlockDim * kBlockDim; }

Lattice latticeFromContents(const openvdb::FloatGrid& vg, double h, float bandwidth, const std::string& path) {
  openvdb::CoordBBox box = vg.evalActiveVoxelBoundingBox();
  if (box.empty()) throw Error(path, "grid '" + vg.getName() + "' has no active voxels");
  const int64_t pad = int64_t(std::ceil(bandwidth)) + 1;
  Lattice L;
  for (int a = 0; a < 3; ++a) {
    const int64_t lo = floorToBlock(int64_t(box.min()[a]) - pad), hi = int64_t(box.max()[a]) + pad;
    const int64_t nb = (hi - lo) / kBlockDim + 1;
    // Bounded so that every index computed from the lattice stays within int32.
    if (lo < std::numeric_limits<int32_t>::min() || hi > std::numeric_limits<int32_t>::max() - 2 * kBlockDim ||
        nb > kMaxBlocksPerAxis)
      throw Error(path, "grid '" + vg.getName() + "' is too large to import");
    L.lo[a] = int32_t(lo);
    L.blocks[a] = int32_t(nb);
  }
  const openvdb::Vec3d o = vg.transform().indexToWorld(L.lo);
  L.origin = {o[0], o[1], o[2]};
  L.h = h;
  L.bandwidth = bandwidth;
  return L;
}

// Where an untouched OpenVDB leaf goes, or the constant of a tile that lies inside the band.
struct LeafSource {
  const VdbLeaf* leaf;
  float constant;
};

void fillLeaf(Block& dst, const LeafSource& src, float bg, const std::string& path) {
  for (int z = 0; z < kBlockDim; ++z)
    for (int y = 0; y < kBlockDim; ++y)
      for (int x = 0; x < kBlockDim; ++x) {
        float v = src.leaf ? src.leaf->getValue(VdbLeaf::coordToOffset(openvdb::Coord(x, y, z))) : src.constant;
        if (std::isnan(v)) throw Error(path, "level set holds a NaN value");
        dst.v[localIndex(x, y, z)] = std::clamp(v, -bg, bg);  // SdfGrid leaves stay within the band
      }
}

SdfGrid importGrid(const openvdb::FloatGrid& vg, const Lattice& L, const std::string& path) {
  SdfGrid g;
  try {
    g = SdfGrid(L.origin, L.h, L.blocks, L.bandwidth);
  } catch (const Error& e) {
    throw Error(path, e.problem());
  }
  const float vdbBg = vg.background();
  auto acc = vg.getConstAccessor();
  std::vector<int64_t> leafBlocks;
  std::vector<LeafSource> sources;
  for (int64_t b = 0; b < int64_t(g.blockCount()); ++b) {
    const Coord o = blockOrigin(g.blockCoord(b));
    const openvdb::Coord at = L.lo + toVdb(o);
    if (const VdbLeaf* leaf = acc.probeConstLeaf(at)) {
      leafBlocks.push_back(b);
      sources.push_back({leaf, 0});
      continue;
    }
    // No leaf: the whole 8^3 block lies in one tile, so one value classifies it.
    const float v = acc.getValue(at);
    if (std::isnan(v)) throw Error(path, "level set holds a NaN value");
    if (v <= -vdbBg) {
      g.setTile(g.blockCoord(b), true);
    } else if (v < vdbBg) {
      leafBlocks.push_back(b);  // an active tile within the band keeps its exact value
      sources.push_back({nullptr, v});
    }
  }
  g.setLeaves(leafBlocks);
  for (size_t s = 0; s < sources.size(); ++s) fillLeaf(g.leaf(int32_t(s)), sources[s], g.background(), path);
  return g;
}

SdfGrid fromVdb(const openvdb::FloatGrid& vg, const std::string& path) {
  const auto cls = vg.getGridClass();
  if (cls != openvdb::GRID_LEVEL_SET && cls != openvdb::GRID_UNKNOWN)
    throw Error(path,
                "grid '" + vg.getName() + "' is a " + openvdb::GridBase::gridClassToString(cls) + ", not a level set");
  const double h = checkTransform(vg.transform(), path);
  const float bg = vg.background();
  if (!(bg > 0) || !std::isfinite(bg))
    throw Error(path, "level set background must be a positive distance (found " + std::to_string(bg) + ")");
  const float bandwidth = float(bg / h);
  if (!(bandwidth >= 1.0f))
    throw Error(path, "level set narrow band is under one voxel wide (background " + std::to_string(bg) +
                          ", voxel size " + std::to_string(h) + ")");
  Lattice L;
  if (!latticeFromMetadata(vg, h, L)) L = latticeFromContents(vg, h, bandwidth, path);
  return importGrid(vg, L, path);
}

// OpenVDB's scale map refuses a voxel whose volume is within 3 * 1e-15 of zero ("Non-zero scale values
// required"), and a transform far from the origin loses its scale to rounding the same way, or cannot be
// inverted ("Inversion of singular 4x4 matrix"): both came out as a failed write. The first is checked
// before any work; the second is known only once OpenVDB tries, and is reported with its cause.
std::string shortNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

Error transformFailure(const std::string& path, const SdfGrid& g, const std::string& why) {
  const Vec3& o = g.origin();
  return Error(path, "cannot write: OpenVDB cannot represent voxel size " + shortNumber(g.voxelSize()) +
                         " at origin (" + shortNumber(o.x) + ", " + shortNumber(o.y) + ", " + shortNumber(o.z) + ") (" +
                         oneLine(why) + "); move the model nearer the origin or change its scale");
}

void writeVdb(const std::string& path, const SdfGrid& grid, const std::string& gridName) {
  if (grid.blockCount() == 0) throw Error(path, "cannot write: the grid is empty");
  const double h = grid.voxelSize(), hMin = std::cbrt(3.0 * openvdb::math::Tolerance<double>::value());
  if (!(h >= 1.01 * hMin))
    throw Error(path, "cannot write: voxel size " + shortNumber(h) + " is below the smallest OpenVDB stores (" +
                          shortNumber(hMin) + "); scale the model up or use a coarser voxel size");
  initOpenVdb();
  try {
    openvdb::FloatGrid::Ptr vg = exportGrid(grid, gridName);
    writeStreamAtomically(path, [&](std::ostream& out) {
      try {
        CheckedArchive().writeTo(out, {vg});
      } catch (const openvdb::ArithmeticError& e) {
        throw transformFailure(path, grid, e.what());
      }
    });
  } catch (const openvdb::ArithmeticError& e) {
    throw transformFailure(path, grid, e.what());
  }
}

SdfGrid readVdb(const std::string& path, const std::string& gridName) {
  io::checkRegularFile(path);  // OpenVDB would wait forever on a fifo
  initOpenVdb();
  try {
    openvdb::io::File file(path);
    file.open(/*delayLoad*/ false);  // read everything now; the file may change after we return
    openvdb::FloatGrid::Ptr vg = pickGrid(file, path, gridName);
    file.close();
    return fromVdb(*vg, path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path, "cannot read OpenVDB file: " + oneLine(e.what()));
  }
}

// lm::Error (and anything else) becomes a VdbFailure at the module boundary.
template <class F>
bool guarded(detail::VdbFailure* failure, const std::string& path, F&& f) {
  try {
    f();
    return true;
  } catch (const Error& e) {
    *failure = {e.source(), e.problem()};
  } catch (const std::exception& e) {
    *failure = {path, oneLine(e.what())};
  }
  return false;
}

bool moduleWrite(const std::string& path, const SdfGrid& grid, const std::string& gridName,
                 detail::VdbFailure* failure) {
  return guarded(failure, path, [&] { writeVdb(path, grid, gridName); });
}

bool moduleRead(const std::string& path, const std::string& gridName, SdfGrid* out, detail::VdbFailure* failure) {
  return guarded(failure, path, [&] { *out = readVdb(path, gridName); });
}

}  // namespace

}  // namespace lm

extern "C" __attribute__((visibility("default"))) const lm::detail::VdbModuleApi* levelmorph_vdb_module() {
  static const lm::detail::VdbModuleApi api{lm::detail::kVdbModuleVersion, &lm::moduleWrite, &lm::moduleRead};
  return &api;
}
