// Benchmark: Breen-Whitaker morphing of a sphere (r = 0.5) into a cube (side 0.8), both centred at the
// origin, voxel = 1/N of the 1.0 bounding box, narrow band 3 voxels, converged when the front is within
// 0.5 voxel of the cube. Compares OpenVDB's tools::LevelSetMorphing (HJ-WENO5, TVD-RK2, the tracker
// re-normalising the band after every step, all its defaults) with levelmorph's engines, in the same run:
//   openvdb      LevelSetMorphing::advect, one CFL step per call, convergence checked between calls
//                (not timed)
//   lm-pde       levelmorph's PDE engine alone (detail::PdeMorpher: HJ-WENO5, TVD-RK3, same criterion)
//   lm-morph-*   the whole lm::morph() pipeline (rasterisation, engine, 2 frames, frame records), for the
//                PDE and arrival-time engines, when lm::morph is built
// Every case runs in a child process so its peak RSS is its own; times are medians over --reps runs
// (wall time; the CPU time of all threads of the same run is shown too, as the machine may be shared).
// The ratio is OpenVDB's wall time over the engine's.
//
// The convergence measure is the same for all: max |f_B| over the zero crossings of phi on the lattice
// edges, f_B (the cube's exact distance) interpolated linearly like the crossing, in voxels.
//
// Note the speeds differ by design: OpenVDB's speed is the target's narrow-band value, clamped to
// +-3 voxels, so a front far from the cube moves at most 3 voxels per unit time; levelmorph uses the full
// distance f_B (the seed's eq. 4), so far fronts move faster in pseudo-time while every step still moves
// the front by at most cfl voxels.
//
// usage: bench_morph_openvdb [--n400 | --n N] [--reps R] [--threads T] [--only openvdb|lm-pde|lm-morph]
//   default N = 100 and 200 (and 400 with --n400), --n runs one size; reps default 5 / 3 / 1 by size.
#include <omp.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetMorph.h>
#include <openvdb/tools/LevelSetPlatonic.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "../src/levelset/morph_pde.h"
#include "levelmorph/rasterise.h"
#include "levelmorph/solid.h"
#include "levelmorph/target_field.h"

// lm::morph lives in src/levelset/morph.cpp; the layer globs its folder, so the file's presence means
// the symbol links.
#if __has_include("../src/levelset/morph.cpp")
#define LM_HAVE_MORPH 1
#include "levelmorph/morph.h"
#else
#define LM_HAVE_MORPH 0
#endif

namespace {

constexpr double kSphereR = 0.5, kCubeSide = 0.8, kTolerance = 0.5;
constexpr int kMaxSteps = 20000;

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }
// CPU time of the whole process (all threads), seconds.
double cpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
// Wall and CPU time of a timed region.
struct Timer {
  Clock::time_point wall = Clock::now();
  double cpu = cpuSeconds();
  void add(double& w, double& c) const {
    w += seconds(wall, Clock::now());
    c += cpuSeconds() - cpu;
  }
};
// Median of wall times, with the CPU time of the same repetition.
void median(std::vector<std::pair<double, double>> t, double& wall, double& cpu) {
  std::sort(t.begin(), t.end());
  wall = t[t.size() / 2].first;
  cpu = t[t.size() / 2].second;
}

double cubeDistance(double x, double y, double z) {
  const double hs = 0.5 * kCubeSide;
  const double qx = std::fabs(x) - hs, qy = std::fabs(y) - hs, qz = std::fabs(z) - hs;
  const double ox = std::max(qx, 0.0), oy = std::max(qy, 0.0), oz = std::max(qz, 0.0);
  return std::sqrt(ox * ox + oy * oy + oz * oz) + std::min(std::max({qx, qy, qz}), 0.0);
}

struct Result {
  int steps = 0;
  double seconds = 0;  // median wall time
  double cpu = 0;      // CPU time (all threads) of that repetition
  double front = 0;    // final front distance, voxels
  double gridMB = 0;   // the morphing grid at the end
  double peakMB = 0;   // peak RSS of the child process
  int converged = 0;
  char note[96] = {};
};

// --- OpenVDB ---------------------------------------------------------------------------------------

double openvdbFront(const openvdb::FloatGrid& g) {
  using namespace openvdb;
  const double h = g.voxelSize()[0];
  auto acc = g.getConstAccessor();
  double m = 0;
  for (auto it = g.tree().cbeginValueOn(); it; ++it) {
    const Coord c = it.getCoord();
    const float v = *it;
    const Vec3d p = g.indexToWorld(c);
    const double fa = cubeDistance(p.x(), p.y(), p.z());
    for (int a = 0; a < 3; ++a) {
      Coord n = c;
      n[a] += 1;
      const float w = acc.getValue(n);
      if ((w < 0) == (v < 0)) continue;
      Vec3d q = p;
      q[a] += h;
      const double fb = cubeDistance(q.x(), q.y(), q.z());
      const double t = double(v) / (double(v) - double(w));
      m = std::max(m, std::fabs(fa + t * (fb - fa)));
    }
  }
  return m / h;
}

Result runOpenvdb(int n, int reps) {
  using namespace openvdb;
  const float h = float(1.0 / n), halfWidth = 3.0f;
  FloatGrid::Ptr target = tools::createLevelSetCube<FloatGrid>(float(kCubeSide), Vec3f(0.0f), h, halfWidth);
  Result r;
  std::vector<std::pair<double, double>> times;
  for (int rep = 0; rep < reps; ++rep) {
    FloatGrid::Ptr phi = tools::createLevelSetSphere<FloatGrid>(float(kSphereR), Vec3f(0.0f), h, halfWidth);
    tools::LevelSetMorphing<FloatGrid> morph(*phi, *target);
    morph.setSpatialScheme(math::HJWENO5_BIAS);
    morph.setTemporalScheme(math::TVD_RK2);
    // One call = one CFL step: |speed| <= the target's background (3 voxels), so dt_cfl >= this, and
    // advect(0, chunk) then ends after exactly one step (a shorter one only if dt_cfl were smaller).
    const float chunk = (0.9f / std::sqrt(3.0f)) * h / (halfWidth * h);
    double t = 0, c = 0;
    size_t steps = 0;
    double front = openvdbFront(*phi);
    while (front > kTolerance && steps < size_t(kMaxSteps)) {
      const Timer timer;
      const size_t k = morph.advect(0.0f, chunk);
      timer.add(t, c);
      if (k == 0) break;
      steps += k;
      front = openvdbFront(*phi);
    }
    times.push_back({t, c});
    r.steps = int(steps);
    r.front = front;
    r.converged = front <= kTolerance;
    r.gridMB = double(phi->memUsage()) / (1 << 20);
  }
  median(times, r.seconds, r.cpu);
  return r;
}

// --- levelmorph --------------------------------------------------------------------------------------

lm::SdfGrid lattice(int n) {
  lm::LatticeOptions lo;
  lo.resolution = n;
  return lm::makeLattice(lm::BBox{{-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}}, lo);
}

Result runLmPde(int n, int reps) {
  const lm::SdfGrid lat = lattice(n);
  lm::SdfGrid phi = lat;
  lm::rasteriseSolid(lm::Solid::sphere(kSphereR), phi);
  Result r;
  std::vector<std::pair<double, double>> times;
  for (int rep = 0; rep < reps; ++rep) {
    lm::TargetField target(lm::Solid::cube(kCubeSide), lat);  // f_B blocks are computed lazily, timed
    double t = 0, c = 0;
    const Timer timer;
    lm::detail::PdeMorpher m(phi, target, lm::PdeOptions{});
    m.advance(1e9, kTolerance, kMaxSteps);
    timer.add(t, c);
    times.push_back({t, c});
    r.steps = m.steps();
    r.front = m.frontDistanceVoxels();
    r.converged = r.front <= kTolerance;
    r.gridMB = double(m.phi().memoryBytes()) / (1 << 20);
  }
  median(times, r.seconds, r.cpu);
  return r;
}

// The whole lm::morph() pipeline for one engine. Returns false when lm::morph is not built.
bool runLmMorph(int n, int reps, bool pde, Result& r) {
#if LM_HAVE_MORPH
  lm::MorphOptions opt;
  opt.lattice.resolution = n;
  opt.frames = 2;
  opt.tolerance = kTolerance;
  opt.maxSteps = kMaxSteps;
  opt.engine = pde ? lm::MorphEngine::Pde : lm::MorphEngine::Arrival;
  std::vector<std::pair<double, double>> times;
  for (int rep = 0; rep < reps; ++rep) {
    double front = 0, t = 0, c = 0;
    const Timer timer;
    const lm::MorphResult res = lm::morph(lm::Solid::sphere(kSphereR), lm::Solid::cube(kCubeSide), opt,
                                          [&](const lm::SdfGrid& g, lm::FrameRecord& rec) {
                                            front = rec.maxDistanceVoxels;
                                            r.gridMB = double(g.memoryBytes()) / (1 << 20);
                                          });
    timer.add(t, c);
    times.push_back({t, c});
    r.steps = res.steps;
    r.front = front;
    r.converged = res.converged;
    std::snprintf(r.note, sizeof r.note, "%s", res.note.c_str());
  }
  median(times, r.seconds, r.cpu);
  return true;
#else
  (void)n, (void)reps, (void)pde, (void)r;
  return false;
#endif
}

// --- harness -------------------------------------------------------------------------------------------

enum class Engine { Openvdb, LmPde, LmMorphPde, LmMorphArrival };
const char* name(Engine e) {
  switch (e) {
    case Engine::Openvdb:
      return "openvdb";
    case Engine::LmPde:
      return "lm-pde";
    case Engine::LmMorphPde:
      return "lm-morph-pde";
    case Engine::LmMorphArrival:
      return "lm-morph-arrival";
  }
  return "?";
}

// Runs one case in a child process (own peak RSS; nothing threaded runs in the parent before the fork).
bool runCase(Engine e, int n, int reps, int threads, Result& out) {
  int fd[2];
  if (pipe(fd) != 0) return false;
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    close(fd[0]);
    std::unique_ptr<tbb::global_control> tbbLimit;
    if (threads > 0) {
      omp_set_num_threads(threads);
      tbbLimit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
    }
    openvdb::initialize();
    Result r;
    bool ok = true;
    switch (e) {
      case Engine::Openvdb:
        r = runOpenvdb(n, reps);
        break;
      case Engine::LmPde:
        r = runLmPde(n, reps);
        break;
      case Engine::LmMorphPde:
        ok = runLmMorph(n, reps, true, r);
        break;
      case Engine::LmMorphArrival:
        ok = runLmMorph(n, reps, false, r);
        break;
    }
    struct rusage ru {};
    getrusage(RUSAGE_SELF, &ru);
    r.peakMB = double(ru.ru_maxrss) / 1024;
    if (!ok) r.steps = -1;
    const ssize_t w = write(fd[1], &r, sizeof r);
    _exit(w == ssize_t(sizeof r) ? 0 : 1);
  }
  close(fd[1]);
  Result r;
  const ssize_t got = read(fd[0], &r, sizeof r);
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (got != ssize_t(sizeof r) || !WIFEXITED(status) || WEXITSTATUS(status) != 0 || r.steps < 0) return false;
  out = r;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  bool n400 = false;
  int reps = 0, threads = 0, onlyN = 0;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--n400")
      n400 = true;
    else if (a == "--reps" && i + 1 < argc)
      reps = std::atoi(argv[++i]);
    else if (a == "--threads" && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (a == "--only" && i + 1 < argc)
      only = argv[++i];
    else if (a == "--n" && i + 1 < argc)
      onlyN = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--n400 | --n N] [--reps R] [--threads T] [--only openvdb|lm-pde|lm-morph]\n",
                   argv[0]);
      return 2;
    }
  }
  std::vector<int> sizes{100, 200};
  if (n400) sizes.push_back(400);
  if (onlyN > 0) sizes = {onlyN};
  std::vector<Engine> engines;
  for (Engine e : {Engine::Openvdb, Engine::LmPde, Engine::LmMorphPde, Engine::LmMorphArrival})
    if (only.empty() || std::string(name(e)).rfind(only, 0) == 0) engines.push_back(e);

  std::printf("sphere r=%.2f -> cube side %.2f, voxel = 1/N, band 3, converged at front <= %.1f voxel%s\n", kSphereR,
              kCubeSide, kTolerance, LM_HAVE_MORPH ? "" : "  (lm::morph not built: lm-morph-* skipped)");
  std::printf("threads: %s\n\n", threads > 0 ? std::to_string(threads).c_str() : "all");
  std::printf("%5s  %-17s %6s %10s %9s %9s %9s %9s %5s %18s\n", "N", "engine", "steps", "wall [s]", "cpu [s]", "front",
              "grid MB", "peak MB", "reps", "openvdb/this (cpu)");
  for (int n : sizes) {
    const int r = reps > 0 ? reps : (n <= 100 ? 5 : (n <= 200 ? 3 : 1));
    double vdb = 0, vdbCpu = 0;
    for (Engine e : engines) {
      Result res;
      if (!runCase(e, n, r, threads, res)) {
        std::printf("%5d  %-17s %s\n", n, name(e),
                    e >= Engine::LmMorphPde && !LM_HAVE_MORPH ? "(not built)" : "FAILED");
        continue;
      }
      if (e == Engine::Openvdb) vdb = res.seconds, vdbCpu = res.cpu;
      char ratio[48] = "";
      if (vdb > 0 && e != Engine::Openvdb)
        std::snprintf(ratio, sizeof ratio, "%.2fx (%.2fx)", vdb / res.seconds, vdbCpu / res.cpu);
      std::printf("%5d  %-17s %6d %10.3f %9.3f %9.3f %9.1f %9.1f %5d %18s%s%s\n", n, name(e), res.steps, res.seconds,
                  res.cpu, res.front, res.gridMB, res.peakMB, r, ratio, res.converged ? "" : "  NOT CONVERGED ",
                  res.note);
      std::fflush(stdout);
    }
  }
  return 0;
}
