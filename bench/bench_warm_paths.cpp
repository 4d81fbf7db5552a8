// Warm-start benchmark (issue 15): the triad's three morph paths (docs/FLOW.md, examples/triad_paths.sh),
// every frame's drag evaluated cold, as before (uniform fields, a fixed `iterations` run, doubled once when
// Cd has not settled), and warm (the previous frame's converged case mapped onto the frame's mesh, stopped
// when Cd's window criterion holds past the warm floor), in one process, frame by frame interleaved (cold
// k, warm k, ...), so both see the same load on a shared machine.
//
//   bench_warm_paths [--mesh default|coarse] [--paths AB,BC,CA] [--frames 7] [--re 1e4] [--iterations 400]
//                    [--warm-min N] [--np N] [--out DIR] [--no-chain] [--reuse-cold] [--floor-study]
//                    [--cold-only] [--start-from CASE]
//
// A is the cylinder (axis along the flow, l/d = 1), B the cone (apex upstream), C the cube, all of bounding
// size 1 at the origin; the paths are A->B, B->C, C->A with `frames` shapes each (morph at the default
// lattice). The warm run's first frame starts cold (stopped on convergence past the cold floor) unless the
// previous path ended on the same shape (--no-chain turns that off): B->C's first frame is B, the last of
// A->B. --reuse-cold reads a cold frame's evaluation.json left by an earlier run of the same --out instead
// of solving it again (its wall time is the stored one), where that run's evaluator had the same name. --start-from
// CASE chains a run to an earlier one: `--paths BC --start-from OUT/AB/warm/frame_006` starts B->C's first frame from
// A->B's last.
//
// --floor-study measures which warm floor is safe: each frame also runs warm from the same solution without
// stopping (to the ceiling), and for each candidate floor F its Cd history says where the stop would have
// come (the first iteration n >= F at which the window criterion holds) and the Cd it would have
// returned; printed per F: the largest |Cd(F) - Cd cold| and the mean n over the frames. It reads the cold
// floor (min_iterations) the same way off the cold runs' own histories (no extra solve), against their Cd at
// the end of the fixed run; --cold-only skips the warm runs (with --reuse-cold: the cold study of an earlier
// --out, nothing solved).
//
// Prints per frame: cells, iterations, converged, Cd cold and warm, their difference; per path: total
// solver iterations, wall seconds (mesh + map + solve) and the CPU seconds of the OpenFOAM programs of each
// mode, and the ratios cold / warm. Writes
// DIR/bench_warm_paths.json with every figure. Cases are kept under DIR/<path>/{cold,warm}/frame_NNN.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "levelmorph/error.h"
#include "levelmorph/evaluation_json.h"
#include "levelmorph/morph_run.h"
#include "levelmorph/openfoam.h"
#include "levelmorph/solid.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct Args {
  std::string mesh = "default";
  std::vector<std::string> paths = {"AB", "BC", "CA"};
  int frames = 7;
  double re = 1e4;
  int iterations = 400;
  int warmMin = -1;  // -1: the option's default
  int np = 1;
  std::string out = "out/bench_warm_paths";
  bool chain = true;
  bool reuseCold = false;
  bool floorStudy = false;
  bool coldOnly = false;
  std::string startFrom;  // the first path's first warm frame starts from this case (e.g. an earlier run's)
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "bench_warm_paths: %s\nusage: bench_warm_paths [--mesh default|coarse] [--paths AB,BC,CA] "
               "[--frames 7] [--re 1e4] [--iterations 400] [--warm-min N] [--np N] [--out DIR] [--no-chain] "
               "[--reuse-cold] [--floor-study] [--cold-only] [--start-from CASE]\n",
               why);
  std::exit(2);
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value after " + f).c_str());
      return argv[++i];
    };
    if (f == "--mesh")
      a.mesh = value();
    else if (f == "--paths") {
      a.paths.clear();
      std::stringstream ss(value());
      std::string p;
      while (std::getline(ss, p, ','))
        if (!p.empty()) a.paths.push_back(p);
    } else if (f == "--frames")
      a.frames = std::atoi(value().c_str());
    else if (f == "--re")
      a.re = std::atof(value().c_str());
    else if (f == "--iterations")
      a.iterations = std::atoi(value().c_str());
    else if (f == "--warm-min")
      a.warmMin = std::atoi(value().c_str());
    else if (f == "--np")
      a.np = std::atoi(value().c_str());
    else if (f == "--out")
      a.out = value();
    else if (f == "--no-chain")
      a.chain = false;
    else if (f == "--reuse-cold")
      a.reuseCold = true;
    else if (f == "--floor-study")
      a.floorStudy = true;
    else if (f == "--cold-only")
      a.coldOnly = true;
    else if (f == "--start-from")
      a.startFrom = value();
    else
      usage(("unknown option " + f).c_str());
  }
  for (const auto& p : a.paths)
    if (p != "AB" && p != "BC" && p != "CA") usage(("unknown path " + p + " (AB, BC, CA)").c_str());
  if (a.frames < 2) usage("--frames must be at least 2");
  return a;
}

std::string shapeSpec(char s) {
  switch (s) {
    case 'A':
      return "cylinder:r=0.5,h=1,rot=0,90,0";  // axis along x: the flat face meets the flow
    case 'B':
      return "cone:r=0.5,h=1,rot=0,-90,0";  // axis along x, apex upstream
    default:
      return "box:size=1";
  }
}

double diag(const lm::Evaluation& e, const char* k) {
  const auto it = e.diagnostics.find(k);
  return it == e.diagnostics.end() ? NAN : it->second;
}

double cdOf(const lm::Evaluation& e) { return e.ok() ? e.objectives.at("cd") : NAN; }

// CPU seconds of every child process waited for so far (the OpenFOAM programs an evaluation runs): on a
// shared machine the wall time follows the load, the CPU time follows the work.
double childCpu() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Runs `f` (an evaluation) and stores the CPU seconds of its programs as the diagnostic "cpu_seconds",
// also in DIR/cpu_seconds so that --reuse-cold finds it.
template <class F>
lm::Evaluation withCpu(const fs::path& dir, F f) {
  const double c0 = childCpu();
  lm::Evaluation e = f();
  e.diagnostics["cpu_seconds"] = childCpu() - c0;
  std::ofstream(dir / "cpu_seconds") << e.diagnostics["cpu_seconds"] << "\n";
  return e;
}

char frameName[32];
const char* frame(int k) {
  std::snprintf(frameName, sizeof frameName, "frame_%03d", k);
  return frameName;
}

// Where a stop past each candidate floor F would have come on one Cd history (the first iteration n >= F at
// which the window criterion holds, the runner's own rule; the whole run if never) and the Cd it would have
// returned, against a reference Cd; accumulated over a path's frames.
struct FloorStudy {
  std::vector<int> floors;
  std::vector<double> worst, iterations;
  int frames = 0;

  explicit FloorStudy(std::vector<int> f)
      : floors(std::move(f)), worst(floors.size(), 0), iterations(floors.size(), 0) {}

  void add(const std::vector<double>& h, const lm::WindowCriterion& criterion, double cdRef) {
    // A history that never settles (an unsteady wake) says nothing about a floor: it runs to the ceiling
    // whatever the floor is, and its Cd at the ceiling is one point of its swing.
    if (lm::firstConvergedCount({{&h, criterion}}, 0) == 0) {
      std::printf(" never converged in %zu iterations: not counted\n", h.size());
      return;
    }
    ++frames;
    for (size_t f = 0; f < floors.size(); ++f) {
      size_t n = lm::firstConvergedCount({{&h, criterion}}, floors[f]);
      if (n == 0) n = h.size();
      const double cdF = lm::windowStatistics(std::vector<double>(h.begin(), h.begin() + long(n)), criterion).mean;
      const double dF = 100 * (cdF - cdRef) / cdRef;
      worst[f] = std::max(worst[f], std::fabs(dF));
      iterations[f] += double(n);
      std::printf(" F%d: n %zu %+.3f%%", floors[f], n, dF);
    }
    std::printf("\n");
  }

  // Prints the path's line and returns it as JSON (null when no frame was studied).
  nlohmann::json summary(const char* what, const std::string& path) const {
    if (frames == 0) return nullptr;
    nlohmann::json j = nlohmann::json::array();
    std::printf("%s floor study, path %s (%d frames):", what, path.c_str(), frames);
    for (size_t f = 0; f < floors.size(); ++f) {
      std::printf(" F%d: largest |dCd| %.3f%%, mean stop %.0f;", floors[f], worst[f], iterations[f] / frames);
      j.push_back({{"floor", floors[f]},
                   {"largest_cd_difference_percent", worst[f]},
                   {"mean_iterations", iterations[f] / frames}});
    }
    std::printf("\n");
    return j;
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress, line by line, also into a log file
  const Args a = parse(argc, argv);
  try {
    lm::OpenFoamOptions base;
    base.re = a.re;
    base.iterations = a.iterations;
    base.np = a.np;
    lm::applyMeshPreset(base, a.mesh);
    lm::OpenFoamOptions cold = base, warm = base;
    cold.stopWhenConverged = false;  // as before issue 15: fixed iterations, doubled once when unsettled
    cold.warmStart = false;
    if (a.warmMin >= 0) warm.warmMinIterations = a.warmMin;
    lm::checkOpenFoamOptions(warm);
    lm::requireOpenFoam(base);
    fs::create_directories(a.out);

    std::printf(
        "warm-start benchmark: mesh %s, Re %g, %d frames per path, cold: %d iterations fixed (doubled once "
        "when unsettled); warm: stop on convergence, floors cold %d / warm %d, ceiling %d; window %d, "
        "tolerance %g\n",
        a.mesh.c_str(), a.re, a.frames, cold.iterations, warm.minIterations, warm.warmMinIterations, warm.iterations,
        warm.averageWindow, warm.cdTolerance);
    nlohmann::json report;
    report["mesh"] = a.mesh;
    report["re"] = a.re;
    report["frames"] = a.frames;
    report["iterations"] = a.iterations;
    report["min_iterations"] = warm.minIterations;
    report["warm_min_iterations"] = warm.warmMinIterations;
    report["paths"] = nlohmann::json::array();
    std::string lastWarm = a.startFrom;  // the previous path's last warm case (the same shape as this path's first)
    long allCold = 0, allWarm = 0;
    double allColdSec = 0, allWarmSec = 0, allColdCpu = 0, allWarmCpu = 0, worstDiff = 0;

    for (const std::string& path : a.paths) {
      const fs::path root = fs::path(a.out) / path;
      lm::MorphOptions mo;
      mo.frames = a.frames;
      lm::MorphOutput mout;
      mout.dir = (root / "morph").string();
      mout.vtp = false;
      mout.sourceName = std::string(1, path[0]);
      mout.targetName = std::string(1, path[1]);
      if (!fs::exists(root / "morph" / "frames" / "frame_000.stl")) {
        const lm::MorphResult mr =
            lm::morphToFolder(lm::parseSolidSpec(shapeSpec(path[0])), lm::parseSolidSpec(shapeSpec(path[1])), mo, mout);
        if (!mr.converged) std::printf("  (morph %s did not converge: %s)\n", path.c_str(), mr.note.c_str());
      }
      std::printf("\n== path %c -> %c\n%5s %7s | %5s %4s %9s %7s | %5s %4s %9s %7s %5s | %8s\n", path[0], path[1],
                  "frame", "cells", "it", "conv", "Cd cold", "s", "it", "conv", "Cd warm", "s", "warm", "dCd %");
      nlohmann::json pj;
      pj["path"] = path;
      pj["frames"] = nlohmann::json::array();
      long itCold = 0, itWarm = 0;
      const int w = warm.averageWindow;
      FloorStudy warmFloors({w, w * 5 / 4, w * 3 / 2, w * 2, w * 3});
      // The cold floor (min_iterations) read off the cold runs' own histories: uniform fields, no mapping.
      FloorStudy coldFloors({w, w * 3 / 2, w * 2, w * 5 / 2, w * 3});
      double secCold = 0, secWarm = 0, cpuCold = 0, cpuWarm = 0;
      std::string prev = a.chain ? lastWarm : "";
      for (int k = 0; k < a.frames; ++k) {
        const std::string stl = (root / "morph" / "frames" / (std::string(frame(k)) + ".stl")).string();
        const fs::path cdir = root / "cold" / frame(k), wdir = root / "warm" / frame(k);
        lm::Evaluation ec;
        // A cold result is reused only from the same evaluator: its name carries every setting that changes
        // Cd (a reuse across the relaxed layer check once compared meshes of 84 % and 100 % layer coverage).
        lm::OpenFoamDragEvaluator evc(cold);
        std::string solvedBy;
        std::getline(std::ifstream(cdir / "evaluator_name"), solvedBy);
        if (a.reuseCold && fs::exists(cdir / "evaluation.json") && solvedBy == evc.name()) {
          std::ifstream in(cdir / "evaluation.json");
          std::stringstream s;
          s << in.rdbuf();
          ec = lm::evaluationFromJson(s.str(), (cdir / "evaluation.json").string());
          std::ifstream cpu(cdir / "cpu_seconds");
          double c = NAN;
          if (cpu >> c) ec.diagnostics["cpu_seconds"] = c;
        } else {
          fs::remove_all(cdir);
          fs::create_directories(cdir);
          ec = withCpu(cdir, [&] { return evc.evaluate(stl, cdir.string(), 0); });
          std::ofstream(cdir / "evaluator_name") << evc.name() << "\n";
        }
        if (a.floorStudy && ec.ok()) {
          const std::vector<double> h = lm::readForceCoeffs(cdir.string()).column("Cd");
          if (!h.empty()) {
            std::printf("      cold floor study (cold to %zu, Cd %.5f):", h.size(), cdOf(ec));
            coldFloors.add(h, lm::dragCriterion(warm), cdOf(ec));
          }
        }
        if (a.coldOnly) {
          itCold += long(diag(ec, "iterations"));
          secCold += ec.seconds;
          cpuCold += diag(ec, "cpu_seconds");
          std::printf("%5d %7.0f | %5.0f %4.0f %9.5f %7.1f | (cold only)\n", k, diag(ec, "cells"),
                      diag(ec, "iterations"), diag(ec, "converged"), cdOf(ec), ec.seconds);
          continue;
        }
        fs::remove_all(wdir);
        fs::create_directories(wdir);
        lm::OpenFoamDragEvaluator evw(warm);
        const lm::Evaluation ew =
            withCpu(wdir, [&] { return evw.evaluateFrom(stl, wdir.string(), 0, lm::StartHint{prev}); });
        if (a.floorStudy && !prev.empty() && ec.ok()) {
          const fs::path fdir = root / "warm_full" / frame(k);
          fs::remove_all(fdir);
          fs::create_directories(fdir);
          lm::OpenFoamOptions full = warm;
          full.stopWhenConverged = false;
          full.doubleIfNotConverged = false;
          const lm::Evaluation ef = lm::runDragCase(stl, fdir.string(), full, prev);
          const std::vector<double> h = lm::readForceCoeffs(fdir.string()).column("Cd");
          if (ef.ok() && !h.empty()) {
            std::printf("      warm floor study (warm to %zu, Cd %.5f, %+.3f%%):", h.size(), cdOf(ef),
                        100 * (cdOf(ef) - cdOf(ec)) / cdOf(ec));
            warmFloors.add(h, lm::dragCriterion(warm), cdOf(ec));
          }
        }
        const double d = 100 * (cdOf(ew) - cdOf(ec)) / cdOf(ec);
        if (std::isfinite(d)) worstDiff = std::max(worstDiff, std::fabs(d));
        itCold += long(diag(ec, "iterations"));
        itWarm += long(diag(ew, "iterations"));
        secCold += ec.seconds;
        secWarm += ew.seconds;
        cpuCold += diag(ec, "cpu_seconds");
        cpuWarm += diag(ew, "cpu_seconds");
        std::printf("%5d %7.0f | %5.0f %4.0f %9.5f %7.1f | %5.0f %4.0f %9.5f %7.1f %5s | %+8.3f\n", k,
                    diag(ec, "cells"), diag(ec, "iterations"), diag(ec, "converged"), cdOf(ec), ec.seconds,
                    diag(ew, "iterations"), diag(ew, "converged"), cdOf(ew), ew.seconds,
                    ew.startedFrom.empty() ? "cold" : "warm", d);
        if (!ec.ok()) std::printf("      cold failed: %s\n", ec.reason.c_str());
        if (!ew.ok()) std::printf("      warm failed: %s\n", ew.reason.c_str());
        if (!ew.note.empty()) std::printf("      warm note: %s\n", ew.note.c_str());
        nlohmann::json fj;
        fj["frame"] = k;
        fj["cold"] = nlohmann::json::parse(lm::evaluationToJson(ec));
        fj["warm"] = nlohmann::json::parse(lm::evaluationToJson(ew));
        fj["cd_difference_percent"] = std::isfinite(d) ? nlohmann::json(d) : nlohmann::json(nullptr);
        pj["frames"].push_back(fj);
        prev = ew.ok() ? wdir.string() : "";
      }
      lastWarm = prev;
      if (a.floorStudy) {
        pj["floor_study"] = warmFloors.summary("warm", path);
        pj["cold_floor_study"] = coldFloors.summary("cold", path);
      }
      allCold += itCold;
      allWarm += itWarm;
      allColdSec += secCold;
      allWarmSec += secWarm;
      pj["iterations_cold"] = itCold;
      pj["iterations_warm"] = itWarm;
      pj["seconds_cold"] = secCold;
      pj["seconds_warm"] = secWarm;
      pj["cpu_seconds_cold"] = cpuCold;
      pj["cpu_seconds_warm"] = cpuWarm;
      report["paths"].push_back(pj);
      if (!a.coldOnly)
        std::printf(
            "path %s: iterations cold %ld, warm %ld (%.2fx fewer); wall cold %.0f s, warm %.0f s (%.2fx less); CPU "
            "cold %.0f s, warm %.0f s (%.2fx less)\n",
            path.c_str(), itCold, itWarm, double(itCold) / double(itWarm), secCold, secWarm, secCold / secWarm, cpuCold,
            cpuWarm, cpuCold / cpuWarm);
      allColdCpu += cpuCold;
      allWarmCpu += cpuWarm;
    }
    if (!a.coldOnly)
      std::printf(
          "\nall paths: iterations cold %ld, warm %ld (%.2fx); wall cold %.0f s, warm %.0f s (%.2fx); CPU cold %.0f s, "
          "warm %.0f s (%.2fx); largest |dCd| %.3f%%\n",
          allCold, allWarm, double(allCold) / double(allWarm), allColdSec, allWarmSec, allColdSec / allWarmSec,
          allColdCpu, allWarmCpu, allColdCpu / allWarmCpu, worstDiff);
    report["iterations_cold"] = allCold;
    report["iterations_warm"] = allWarm;
    report["seconds_cold"] = allColdSec;
    report["seconds_warm"] = allWarmSec;
    report["cpu_seconds_cold"] = allColdCpu;
    report["cpu_seconds_warm"] = allWarmCpu;
    report["largest_cd_difference_percent"] = worstDiff;
    std::ofstream(fs::path(a.out) / "bench_warm_paths.json") << report.dump(2) << "\n";
  } catch (const lm::Error& e) {
    std::fprintf(stderr, "bench_warm_paths: %s\n", e.what());
    return 1;
  }
  return 0;
}
