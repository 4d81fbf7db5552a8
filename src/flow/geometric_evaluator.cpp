// Geometric objectives of a shape: volume, area, compactness, sphericity, distance to a reference.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "levelmorph/error.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/objectives.h"
#include "levelmorph/rasterise.h"
#include "levelmorph/triangle_bvh.h"

namespace lm {

namespace {

bool needsReference(const std::string& o) { return o == "symmetric_difference" || o == "mean_distance"; }

// |A xor B| by sample count on one lattice covering both.
double symmetricDifference(const TriMesh& a, const TriMesh& b, int resolution) {
  BBox box = a.bounds();
  box.add(b.bounds());
  LatticeOptions lo;
  lo.resolution = resolution;
  SdfGrid ga = makeLattice(box, lo);
  SdfGrid gb = ga;
  rasteriseMesh(a, ga);
  rasteriseMesh(b, gb);
  const Coord n = ga.voxelDims();
  const double h = ga.voxelSize();
  long long count = 0;
#pragma omp parallel for reduction(+ : count) schedule(static)
  for (int k = 0; k < n.k; ++k)
    for (int j = 0; j < n.j; ++j)
      for (int i = 0; i < n.i; ++i) count += ga.inside({i, j, k}) != gb.inside({i, j, k});
  return double(count) * h * h * h;
}

// Area-weighted mean over `from`'s triangles (7-point rule: centroid and midpoints of the
// centroid-vertex segments, equal weights) of the distance to `to`.
std::pair<double, double> meanDistanceOneWay(const TriMesh& from, const TriangleBvh& to) {
  double sum = 0, area = 0;
  for (const auto& t : from.triangles) {
    const Vec3 &p = from.vertices[size_t(t[0])], &q = from.vertices[size_t(t[1])], &r = from.vertices[size_t(t[2])];
    const double A = 0.5 * length(cross(q - p, r - p));
    if (!(A > 0)) continue;
    const Vec3 c = (p + q + r) / 3.0;
    const double d =
        (to.distance(c) * 2 + to.distance((c + p) * 0.5) + to.distance((c + q) * 0.5) + to.distance((c + r) * 0.5)) /
        5.0;
    sum += A * d;
    area += A;
  }
  return {sum, area};
}

}  // namespace

std::vector<std::string> GeometricEvaluator::known() {
  return {"volume", "area", "compactness", "sphericity", "symmetric_difference", "mean_distance"};
}

GeometricEvaluator::GeometricEvaluator(GeometricOptions opt) : opt_(std::move(opt)) {
  if (opt_.objectives.empty()) throw Error("objectives", "no objective given");
  const auto k = known();
  bool reference = false;
  for (const auto& o : opt_.objectives) {
    if (std::find(k.begin(), k.end(), o) == k.end()) {
      std::string list;
      for (const auto& n : k) list += (list.empty() ? "" : ", ") + n;
      throw Error("objectives", "unknown geometric objective '" + o + "' (known: " + list + ")");
    }
    reference |= needsReference(o);
  }
  if (reference) {
    if (opt_.reference.empty()) throw Error("reference", "the distance objectives need a reference shape");
    reference_ = readMesh(opt_.reference);
  }
  if (opt_.resolution < 8) throw Error("resolution", "resolution must be at least 8");
}

std::string GeometricEvaluator::name() const {
  std::string n = "geometric:";
  for (size_t i = 0; i < opt_.objectives.size(); ++i) n += (i ? "," : "") + opt_.objectives[i];
  if (!opt_.reference.empty()) n += ":ref=" + std::filesystem::path(opt_.reference).filename().string();
  return n;
}

Evaluation GeometricEvaluator::evaluate(const std::string& stlPath, const std::string& workDir, uint64_t) {
  Evaluation ev;
  ev.workDir = workDir;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const TriMesh m = readMesh(stlPath);
    const MeshStats s = analyse(m);
    ev.diagnostics["triangles"] = double(s.triangles);
    ev.diagnostics["watertight"] = s.watertight() ? 1 : 0;
    ev.diagnostics["genus"] = double(s.genus);
    if (!s.watertight()) ev.note = "the shape is not watertight; volume and distances are approximate";
    for (const auto& o : opt_.objectives) {
      double v = 0;
      if (o == "volume")
        v = s.volume;
      else if (o == "area")
        v = s.area;
      else if (o == "compactness")
        v = s.area > 0 ? s.volume / s.area : 0;
      else if (o == "sphericity")
        v = s.area > 0 ? std::cbrt(std::numbers::pi) * std::pow(6 * std::fabs(s.volume), 2.0 / 3.0) / s.area : 0;
      else if (o == "symmetric_difference")
        v = symmetricDifference(m, reference_, opt_.resolution);
      else if (o == "mean_distance") {
        const TriangleBvh toRef(reference_), toShape(m);
        const auto [s1, a1] = meanDistanceOneWay(m, toRef);
        const auto [s2, a2] = meanDistanceOneWay(reference_, toShape);
        v = (a1 + a2) > 0 ? (s1 + s2) / (a1 + a2) : 0;
      }
      ev.objectives[o] = v;
    }
    ev.status = Evaluation::Status::Done;
  } catch (const Error& e) {
    ev.reason = e.what();
  } catch (const std::bad_alloc&) {
    ev.reason = "out of memory (use a coarser resolution)";
  }
  ev.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return ev;
}

}  // namespace lm
