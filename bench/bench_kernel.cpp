// Kernel benchmark: levelmorph vs OpenVDB on the same inputs, same lattice, same band, same threads.
//
//   bench_kernel [--n2000] [--n LIST] [--cases sphere,cube] [--threads T] [--reps R] [--samples S]
//
// Cases: an ~80k-triangle UV sphere (r = 0.5) and the 12-triangle cube of side 0.8, both centred at the
// origin. For each N the voxel size is h = (largest bbox extent) / N and the band half-width is 3 voxels
// on both sides. Phases timed separately:
//   rasterise  ours: lm::rasterise(mesh, {.resolution = N})
//              OpenVDB: tools::meshToLevelSet<FloatGrid>(xform, points, triangles, 3) (ex = in = 3)
//   extract    ours: lm::extractSurface(grid)   OpenVDB: tools::volumeToMesh(grid, points, tris, quads, 0)
// OpenVDB's transform is given our lattice origin, so both sample exactly the same world points.
// Accuracy: relative volume error of the extracted surface against the exact volume of the input
// polyhedron (divergence theorem on the input mesh), and the largest |value - exact signed distance|
// over random lattice samples inside the band (exact distance to the polyhedron by a BVH), in voxels.
// Times are medians (3 repetitions at N <= 400, 1 above, unless --reps); ratio = OpenVDB / ours, so
// > 1 means levelmorph is faster.
#include <omp.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/rasterise.h"
#include "levelmorph/triangle_bvh.h"

namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// UV sphere: 2 * nu * (nv - 1) triangles, nv = nu / 2; closed, outward (CCW from outside).
lm::TriMesh uvSphere(double r, int nu) {
  const int nv = nu / 2;
  lm::TriMesh m;
  m.vertices.push_back({0, 0, r});
  for (int v = 1; v < nv; ++v) {
    const double th = std::numbers::pi * v / nv;
    for (int u = 0; u < nu; ++u) {
      const double ph = 2 * std::numbers::pi * u / nu;
      m.vertices.push_back({r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r * std::cos(th)});
    }
  }
  m.vertices.push_back({0, 0, -r});
  auto ring = [&](int v, int u) { return 1 + (v - 1) * nu + (u % nu); };
  const int south = int(m.vertices.size()) - 1;
  for (int u = 0; u < nu; ++u) m.triangles.push_back({0, ring(1, u), ring(1, u + 1)});
  for (int v = 1; v < nv - 1; ++v)
    for (int u = 0; u < nu; ++u) {
      m.triangles.push_back({ring(v, u), ring(v + 1, u), ring(v + 1, u + 1)});
      m.triangles.push_back({ring(v, u), ring(v + 1, u + 1), ring(v, u + 1)});
    }
  for (int u = 0; u < nu; ++u) m.triangles.push_back({south, ring(nv - 1, u + 1), ring(nv - 1, u)});
  return m;
}

// Axis-aligned cube [-s/2, s/2]^3 as 12 triangles, CCW from outside.
lm::TriMesh cubeMesh(double s) {
  lm::TriMesh m;
  const double a = 0.5 * s;
  for (int n = 0; n < 8; ++n) m.vertices.push_back({n & 1 ? a : -a, n & 2 ? a : -a, n & 4 ? a : -a});
  const int q[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (auto& f : q) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

double meshVolume(const lm::TriMesh& m) {
  double v = 0;
  for (const auto& t : m.triangles)
    v += lm::dot(m.vertices[size_t(t[0])], lm::cross(m.vertices[size_t(t[1])], m.vertices[size_t(t[2])]));
  return v / 6.0;
}

// Volume of OpenVDB's polygon soup (quads split in two); the sign depends on its winding convention,
// so the magnitude is reported.
double vdbVolume(const std::vector<openvdb::Vec3s>& p, const std::vector<openvdb::Vec3I>& tris,
                 const std::vector<openvdb::Vec4I>& quads) {
  auto tet = [&](uint32_t a, uint32_t b, uint32_t c) {
    const openvdb::Vec3d A(p[a]), B(p[b]), C(p[c]);
    return A.dot(B.cross(C));
  };
  double v = 0;
  for (const auto& t : tris) v += tet(t[0], t[1], t[2]);
  for (const auto& q : quads) v += tet(q[0], q[1], q[2]) + tet(q[0], q[2], q[3]);
  return std::fabs(v / 6.0);
}

struct Case {
  std::string name;
  lm::TriMesh mesh;
  double exactVolume = 0;
  // Exact signed distance at world point p; returns false where the sign cannot be decided cheaply
  // (a thin shell around the surface, excluded from the samples).
  std::function<bool(const lm::Vec3&, double*)> exact;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Row {
  std::string name;
  int n = 0;
  double h = 0;
  double oursRaster = 0, vdbRaster = 0, oursExtract = 0, vdbExtract = 0;
  double oursVolErr = 0, vdbVolErr = 0;  // relative
  double oursMaxErr = 0, vdbMaxErr = 0;  // voxels
  size_t oursSign = 0, vdbSign = 0, samples = 0;
  size_t oursMem = 0, vdbMem = 0;
  size_t oursTris = 0, vdbPolys = 0;
};

long peakRssKiB() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;
}

Row runCase(const Case& c, int n, int reps, size_t nsamples) {
  Row row;
  row.name = c.name;
  row.n = n;
  const lm::LatticeOptions opt{.voxel = 0, .resolution = n, .bandwidth = 3.0f};
  const lm::SdfGrid lattice = lm::makeLattice(c.mesh.bounds(), opt);
  const double h = lattice.voxelSize();
  row.h = h;

  // OpenVDB input: float world points, same triangles; transform = our lattice (index ijk at the same
  // world point as our sample ijk).
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  for (const auto& v : c.mesh.vertices) points.emplace_back(float(v.x), float(v.y), float(v.z));
  for (const auto& t : c.mesh.triangles) triangles.emplace_back(uint32_t(t[0]), uint32_t(t[1]), uint32_t(t[2]));
  auto xform = openvdb::math::Transform::createLinearTransform(h);
  xform->postTranslate(openvdb::Vec3d(lattice.origin().x, lattice.origin().y, lattice.origin().z));

  std::vector<double> tr, te, vr, ve;
  lm::SdfGrid grid;
  lm::TriMesh surf;
  openvdb::FloatGrid::Ptr vgrid;
  std::vector<openvdb::Vec3s> vpoints;
  std::vector<openvdb::Vec3I> vtris;
  std::vector<openvdb::Vec4I> vquads;
  for (int r = 0; r < reps; ++r) {
    grid = lm::SdfGrid();
    surf = lm::TriMesh();
    auto t0 = Clock::now();
    grid = lm::rasterise(c.mesh, opt);
    auto t1 = Clock::now();
    surf = lm::extractSurface(grid);
    auto t2 = Clock::now();
    tr.push_back(seconds(t0, t1));
    te.push_back(seconds(t1, t2));

    vgrid.reset();
    vpoints.clear(), vtris.clear(), vquads.clear();
    vpoints.shrink_to_fit(), vtris.shrink_to_fit(), vquads.shrink_to_fit();
    t0 = Clock::now();
    vgrid = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xform, points, triangles, 3.0f);
    t1 = Clock::now();
    openvdb::tools::volumeToMesh(*vgrid, vpoints, vtris, vquads, 0.0);
    t2 = Clock::now();
    vr.push_back(seconds(t0, t1));
    ve.push_back(seconds(t1, t2));
  }
  row.oursRaster = median(tr), row.oursExtract = median(te);
  row.vdbRaster = median(vr), row.vdbExtract = median(ve);
  row.oursMem = grid.memoryBytes();
  row.vdbMem = vgrid->memUsage();
  row.oursTris = surf.triangleCount();
  row.vdbPolys = vtris.size() + 2 * vquads.size();
  row.oursVolErr = (lm::analyse(surf).volume - c.exactVolume) / c.exactVolume;
  row.vdbVolErr = (vdbVolume(vpoints, vtris, vquads) - c.exactVolume) / c.exactVolume;

  // Band samples: random lattice points near the surface whose exact |distance| < 3 h.
  std::mt19937_64 rng(12345u + unsigned(n));
  const lm::BBox box = c.mesh.bounds().padded(3 * h);
  std::uniform_real_distribution<double> ux(box.lo.x, box.hi.x), uy(box.lo.y, box.hi.y), uz(box.lo.z, box.hi.z);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<lm::Coord> pts;
  pts.reserve(nsamples);
  const bool sphere = c.name == "sphere";
  for (size_t tries = 0; pts.size() < nsamples && tries < 100 * nsamples; ++tries) {
    lm::Vec3 p;
    if (sphere) {  // a random direction at a random radius within the band
      lm::Vec3 d{unit(rng), unit(rng), unit(rng)};
      if (lm::length2(d) > 1 || lm::length2(d) < 1e-6) continue;
      p = lm::normalize(d) * (0.5 + 3 * h * unit(rng));
    } else {
      p = {ux(rng), uy(rng), uz(rng)};
    }
    const lm::Vec3 idx = lattice.indexOf(p);
    const lm::Coord ijk{int32_t(std::lround(idx.x)), int32_t(std::lround(idx.y)), int32_t(std::lround(idx.z))};
    if (!lattice.inDomain(ijk)) continue;
    pts.push_back(ijk);
  }
  std::vector<double> exact(pts.size());
  std::vector<char> use(pts.size());
#pragma omp parallel for schedule(dynamic, 256)
  for (int64_t s = 0; s < int64_t(pts.size()); ++s) {
    double d;
    use[size_t(s)] = c.exact(lattice.worldOf(pts[size_t(s)]), &d) && std::fabs(d) < 3 * h;
    exact[size_t(s)] = d;
  }
  auto acc = vgrid->getConstAccessor();
  for (size_t s = 0; s < pts.size(); ++s) {
    if (!use[s]) continue;
    const lm::Coord& q = pts[s];
    const double d = exact[s];
    const double ours = grid.value(q);
    const double vdb = acc.getValue(openvdb::Coord(q.i, q.j, q.k));
    row.oursMaxErr = std::max(row.oursMaxErr, std::fabs(ours - d) / h);
    row.vdbMaxErr = std::max(row.vdbMaxErr, std::fabs(vdb - d) / h);
    row.oursSign += (ours < 0) != (d < 0) && std::fabs(d) > 1e-6 * h;
    row.vdbSign += (vdb < 0) != (d < 0) && std::fabs(d) > 1e-6 * h;
    ++row.samples;
  }
  return row;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

void usage() {
  std::printf(
      "usage: bench_kernel [--n2000] [--n 100,400,1000] [--cases sphere,cube] [--threads T] [--reps R] "
      "[--samples S]\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> ns{100, 400, 1000};
  std::vector<std::string> cases{"sphere", "cube"};
  int threads = omp_get_num_procs(), reps = 0;
  size_t nsamples = 100000;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto next = [&]() -> std::string {
      if (a + 1 >= argc) {
        usage();
        std::exit(2);
      }
      return argv[++a];
    };
    if (arg == "--n2000") {
      ns.push_back(2000);
    } else if (arg == "--n") {
      ns.clear();
      for (const auto& s : split(next())) ns.push_back(std::atoi(s.c_str()));
    } else if (arg == "--cases") {
      cases = split(next());
    } else if (arg == "--threads") {
      threads = std::atoi(next().c_str());
    } else if (arg == "--reps") {
      reps = std::atoi(next().c_str());
    } else if (arg == "--samples") {
      nsamples = size_t(std::atol(next().c_str()));
    } else {
      usage();
      return arg == "--help" || arg == "-h" ? 0 : 2;
    }
  }
  if (threads < 1) threads = 1;
  omp_set_num_threads(threads);
  tbb::global_control tbbThreads(tbb::global_control::max_allowed_parallelism, size_t(threads));
  openvdb::initialize();

  const double r = 0.5;
  std::vector<Case> all;
  for (const auto& name : cases) {
    Case c;
    c.name = name;
    if (name == "sphere") {
      c.mesh = uvSphere(r, 284);  // 80 088 triangles
      c.exactVolume = meshVolume(c.mesh);
      auto bvh = std::make_shared<lm::TriangleBvh>(c.mesh);
      // The polyhedron is inscribed: |p| >= r is outside; |p| < r - sagitta is inside.
      const double sag = r * (1 - std::cos(std::numbers::pi / 142));
      c.exact = [bvh, r, sag](const lm::Vec3& p, double* d) {
        const double rho = lm::length(p);
        const double u = bvh->distance(p);
        if (rho >= r) return *d = u, true;
        if (rho < r - sag) return *d = -u, true;
        return *d = 0, false;
      };
    } else if (name == "cube") {
      c.mesh = cubeMesh(0.8);
      c.exactVolume = 0.512;
      c.exact = [](const lm::Vec3& p, double* d) {
        const lm::Vec3 q = lm::vabs(p) - lm::Vec3{0.4, 0.4, 0.4};
        const double out = lm::length(lm::vmax(q, lm::Vec3{}));
        *d = out + std::min(std::max({q.x, q.y, q.z}), 0.0);
        return true;
      };
    } else {
      std::fprintf(stderr, "unknown case '%s'\n", name.c_str());
      return 2;
    }
    all.push_back(std::move(c));
  }

  std::printf("levelmorph vs OpenVDB %s, %d thread(s) (OpenMP and TBB), band 3 voxels each side\n",
              openvdb::getLibraryAbiVersionString(), threads);
  for (const auto& c : all)
    std::printf("  %s: %zu triangles, exact volume %.9f\n", c.name.c_str(), c.mesh.triangleCount(), c.exactVolume);
  std::printf(
      "  times: median seconds; ratio = OpenVDB / ours (> 1: levelmorph faster); errors: volume rel., max |phi - d| in "
      "voxels\n\n");
  std::printf("%-6s %5s | %8s %8s %6s | %8s %8s %6s | %9s %9s | %7s %7s %5s | %8s %8s | %9s %9s\n", "case", "N",
              "rast us", "rast vdb", "ratio", "extr us", "extr vdb", "ratio", "vol us", "vol vdb", "dist us",
              "dist vdb", "sgn", "MB us", "MB vdb", "tris us", "tris vdb");
  std::fflush(stdout);
  std::vector<Row> rows;
  for (int n : ns)
    for (const auto& c : all) {
      const int rp = reps > 0 ? reps : (n <= 400 ? 3 : 1);
      Row w = runCase(c, n, rp, nsamples);
      std::printf(
          "%-6s %5d | %8.3f %8.3f %6.2f | %8.3f %8.3f %6.2f | %+9.2e %+9.2e | %7.4f %7.4f %2zu/%-2zu | %8.1f %8.1f | "
          "%9zu %9zu\n",
          w.name.c_str(), w.n, w.oursRaster, w.vdbRaster, w.vdbRaster / w.oursRaster, w.oursExtract, w.vdbExtract,
          w.vdbExtract / w.oursExtract, w.oursVolErr, w.vdbVolErr, w.oursMaxErr, w.vdbMaxErr, w.oursSign, w.vdbSign,
          double(w.oursMem) / (1 << 20), double(w.vdbMem) / (1 << 20), w.oursTris, w.vdbPolys);
      std::fflush(stdout);
      rows.push_back(w);
    }
  std::printf("\n(sgn: wrong signs ours/OpenVDB among the band samples; %zu samples per row at most)\n", nsamples);
  std::printf("peak RSS: %.1f MiB\n", double(peakRssKiB()) / 1024.0);
  return 0;
}
