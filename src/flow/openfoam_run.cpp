// Running OpenFOAM: processes with timeouts, the mesh-solve pipeline, the drag evaluator, domain sizing.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "foam_files.h"
#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluation_json.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/openfoam.h"

extern char** environ;

namespace lm {

std::string openfoamControlDict(const OpenFoamOptions& opt, const CasePlan& p, int endTime);  // openfoam_case.cpp

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// How often `watch` runs while a process runs. Every iteration the solver makes between the objectives
// converging and its seeing the stop is wasted: a warm drag frame makes 20-50 a second (2-5 of a 100-
// iteration run per tenth of a second), and reading the histories costs far less than that.
constexpr double kWatchSeconds = 0.25;

ProcessResult runProcess(const std::vector<std::string>& argv, const std::string& cwd, const std::string& logPath,
                         double timeoutSeconds, const std::vector<std::string>& env,
                         const std::function<void()>& watch) {
  ProcessResult r;
  const auto t0 = Clock::now();
  if (argv.empty()) {
    r.started = false;
    return r;
  }
  // Everything the child needs is prepared before fork: it only calls async-signal-safe functions.
  std::error_code ec;
  const std::string logAbs = logPath.empty() ? std::string("/dev/null") : fs::absolute(logPath, ec).string();
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::vector<std::string> envStore;
  for (char** e = environ; *e; ++e) {
    const std::string s = *e;
    bool replaced = false;
    for (const auto& n : env)
      if (s.substr(0, s.find('=') + 1) == n.substr(0, n.find('=') + 1)) replaced = true;
    if (!replaced) envStore.push_back(s);
  }
  for (const auto& n : env) envStore.push_back(n);
  std::vector<char*> envp;
  for (auto& s : envStore) envp.push_back(s.data());
  envp.push_back(nullptr);

  const pid_t pid = fork();
  if (pid < 0) {
    r.started = false;
    return r;
  }
  if (pid == 0) {
    setpgid(0, 0);
    if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(126);
    const int fd = open(logAbs.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      close(fd);
    }
    const int in = open("/dev/null", O_RDONLY);
    if (in >= 0) dup2(in, 0);
    execvpe(args[0], args.data(), envp.data());
    static const char msg[] = "levelmorph: cannot execute the program\n";
    ssize_t ignored = write(2, msg, sizeof msg - 1);
    (void)ignored;
    _exit(127);
  }
  setpgid(pid, pid);  // also here, so the group exists whichever runs first
  int status = 0;
  bool done = false;
  double lastWatch = 0;
  while (!done) {
    const pid_t w = waitpid(pid, &status, WNOHANG);
    if (w == pid) {
      done = true;
      break;
    }
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    if (timeoutSeconds > 0 && elapsed > timeoutSeconds) {
      r.timedOut = true;
      kill(-pid, SIGTERM);
      for (int i = 0; i < 60 && waitpid(pid, &status, WNOHANG) != pid; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      kill(-pid, SIGKILL);  // the whole group: mpirun's ranks too
      waitpid(pid, &status, 0);
      done = true;
      break;
    }
    if (watch && elapsed - lastWatch >= kWatchSeconds) {
      lastWatch = elapsed;
      watch();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(elapsed < 2 ? 10 : 100));
  }
  kill(-pid, SIGKILL);  // stragglers of a finished leader (orphaned ranks)
  if (WIFEXITED(status)) r.exitCode = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

namespace {

using foam::fatalMessage;
using foam::fmt;
using foam::readFile;

void writeTextFile(const fs::path& p, const std::string& text) { foam::writeText(p, text); }

}  // namespace

void requireOpenFoam(const OpenFoamOptions& opt) {
  foam::requireTools({"blockMesh", "surfaceFeatureExtract", "snappyHexMesh", "checkMesh", "simpleFoam"}, opt.np,
                     opt.foamDir);
}

Evaluation runDragCase(const std::string& stlPath, const std::string& workDir, const OpenFoamOptions& opt,
                       const std::string& startFrom) {
  Evaluation ev;
  ev.workDir = workDir;
  const auto t0 = Clock::now();
  foam::Pipeline pl{opt.timeoutSeconds, fs::path(workDir), t0, ev, {"WM_PROJECT_DIR=" + opt.foamDir}};
  auto finish = [&]() -> Evaluation {
    ev.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    foam::writeEvaluationFile(workDir, ev);
    return ev;
  };
  requireOpenFoam(opt);  // a configuration problem: thrown, not a failed shape

  TriMesh body;
  CasePlan plan;
  try {
    body = readMesh(stlPath);
    const MeshStats st = analyse(body);
    if (!st.watertight())
      ev.note = "the shape is not watertight (" + std::to_string(st.boundaryEdges) + " open edges); meshed anyway";
    plan = planCase(body, opt);
    foam::removePreviousRun(workDir);
    writeCase(workDir, body, opt, plan);
    writeTextFile(fs::path(workDir) / "case.foam", "");  // ParaView opens the case through this file
  } catch (const Error& e) {
    ev.reason = std::string("case set-up: ") + e.what();
    return finish();
  }
  ev.diagnostics["frontal_area"] = plan.frontalArea;
  ev.diagnostics["ref_area"] = plan.refArea;
  ev.diagnostics["ref_length"] = plan.refLength;
  ev.diagnostics["blockage"] = plan.blockage;

  // --- Mesh ---
  const auto tm = Clock::now();
  if (!pl.step("blockMesh", {"blockMesh"})) return finish();
  if (!pl.step("surfaceFeatureExtract", {"surfaceFeatureExtract"})) return finish();
  if (!pl.step("snappyHexMesh", {"snappyHexMesh", "-overwrite"})) return finish();
  const SnappyReport snappy = parseSnappyLog(readFile(pl.dir / "log.snappyHexMesh"));
  ev.diagnostics["layer_coverage"] = layerCoverage(snappy, opt.layers);
  if (snappy.extrudedPercent >= 0) ev.diagnostics["layer_extruded_percent"] = snappy.extrudedPercent;
  // snappyHexMesh exits 0 when it kept the wrong region (locationInMesh inside the body): no inlet faces.
  const auto patches = parseBoundary(readFile(pl.dir / "constant/polyMesh/boundary"));
  auto faces = [&](const std::string& name) -> long {
    long n = 0;
    for (const auto& [p, f] : patches)
      if (p == name || (name == "body" && p.rfind("body", 0) == 0)) n += f;
    return n;
  };
  if (faces("inlet") == 0 || faces("outlet") == 0) {
    ev.reason = "mesh: snappyHexMesh kept the wrong region (no faces on the " +
                std::string(faces("inlet") == 0 ? "inlet" : "outlet") + " patch; locationInMesh (" +
                fmt(plan.locationInMesh.x) + " " + fmt(plan.locationInMesh.y) + " " + fmt(plan.locationInMesh.z) +
                ") is not in the flow region)";
    return finish();
  }
  if (faces("body") == 0) {
    ev.reason = "mesh: the body has no faces in the mesh (the shape is smaller than the cells or outside the domain)";
    return finish();
  }
  if (!pl.checkMesh()) return finish();
  ev.diagnostics["seconds_mesh"] = std::chrono::duration<double>(Clock::now() - tm).count();
  pl.copyInitialFields();

  // --- Warm start: the nearby solution's latest fields mapped onto this mesh (same patch names: every
  // drag case has inlet, outlet, sides and body). Cells the source does not cover keep the uniform fields.
  // At the new wall the case's own conditions apply: noSlip U, omegaWallFunction (which sets the omega of
  // the wall's cells from the first iteration), nutUSpalding; k there starts from the mapped values.
  bool warm = false;
  if (!startFrom.empty() && opt.warmStart) {
    warm = pl.mapSolutionFrom(startFrom);
    if (!warm) pl.copyInitialFields();  // whatever mapFields wrote is replaced by the uniform fields
  }
  ev.diagnostics["warm_start"] = warm ? 1 : 0;

  // --- Solve (and continue once to twice the iterations when Cd has not settled) ---
  const auto ts = Clock::now();
  const bool parallel = opt.np > 1;
  if (parallel && !pl.step("decomposePar", {"decomposePar", "-force"})) return finish();
  // Stop on convergence: past the floor, as soon as Cd's window criterion (the one that judges the result
  // below) holds, the solver is told to write and stop (controlDict is re-read at run time), and the
  // write kept is the last one at or before the iteration where the criterion first held, wherever the
  // solver stopped (foam_files.h, solutionWriteInterval).
  const int floor = std::min(warm ? opt.warmMinIterations : opt.minIterations, opt.iterations);
  ev.diagnostics["min_iterations"] = floor;
  const WindowCriterion criterion = dragCriterion(opt);
  int endTime = opt.iterations;
  bool stopped = false;
  auto watch = [&] {
    if (stopped || !opt.stopWhenConverged) return;
    const std::vector<double> now = readForceCoeffs(workDir).column("Cd");
    if (int(now.size()) < floor || !windowStatistics(now, criterion).converged) return;
    stopped = pl.requestWriteNow();
  };
  WindowStatistics stats;
  std::vector<double> cd;
  size_t ran = 0;  // iterations the solver ran (cd may end earlier: where the criterion first held)
  CoefficientTable table;
  for (int round = 0; round < 2; ++round) {
    const std::string logName = round == 0 ? "simpleFoam" : "simpleFoam.continued";
    stopped = false;
    if (!pl.step(logName, foam::Pipeline::solverCommand("simpleFoam", opt.np), nullptr, watch)) return finish();
    const SolverReport s = parseSolverLog(readFile(pl.dir / ("log." + logName)));
    table = readForceCoeffs(workDir);
    cd = table.column("Cd");
    if (cd.empty()) {
      ev.reason = "solver: no drag history (postProcessing/forceCoeffs/*/coefficient.dat is missing or empty)";
      return finish();
    }
    stats = windowStatistics(cd, criterion);
    if (s.nan || !stats.finite || std::isnan(s.maxInitialResidual)) {
      ev.reason = "solver diverged: NaN in the residuals or Cd at iteration " + std::to_string(s.lastIteration);
      return finish();
    }
    if (s.maxInitialResidual > 1e2 || std::fabs(stats.mean) > 1e3) {
      ev.reason = "solver diverged: residual " + fmt(s.maxInitialResidual) + ", Cd " + fmt(stats.mean) +
                  " at iteration " + std::to_string(s.lastIteration);
      return finish();
    }
    for (const auto& [f, v] : s.lastResiduals) ev.diagnostics["residual_" + f] = v;
    ran = cd.size();
    const size_t n = opt.stopWhenConverged ? firstConvergedCount({{&cd, criterion}}, floor) : 0;
    if (n > 0) {
      cd.resize(n);  // read where the criterion first held, whenever the watcher stopped the solver
      stats = windowStatistics(cd, criterion);
    }
    pl.keepSolutionFor(n, endTime);
    if (stats.converged || !opt.doubleIfNotConverged || round == 1) break;
    endTime = 2 * opt.iterations;
    try {
      writeTextFile(pl.dir / "system/controlDict", openfoamControlDict(opt, plan, endTime));
    } catch (const Error& e) {
      ev.reason = e.what();
      return finish();
    }
  }
  if (parallel && !pl.step("reconstructPar", {"reconstructPar", "-latestTime"})) return finish();
  ev.diagnostics["seconds_solve"] = std::chrono::duration<double>(Clock::now() - ts).count();
  ev.diagnostics["iterations"] = double(cd.size());
  ev.diagnostics["iterations_run"] = double(ran);
  ev.diagnostics["stopped_early"] = stopped && int(ran) < endTime ? 1 : 0;
  ev.diagnostics["converged"] = stats.converged ? 1 : 0;
  ev.diagnostics["cd_std"] = stats.stddev;
  ev.diagnostics["cd_min"] = stats.min;
  ev.diagnostics["cd_max"] = stats.max;
  ev.diagnostics["cd_drift"] = stats.drift;
  ev.diagnostics["cd_last"] = cd.back();
  for (const char* c : {"Cl", "Cs", "Cd(f)", "Cd(r)"}) {
    auto v = table.column(c);
    if (v.empty()) continue;
    v.resize(std::min(v.size(), cd.size()));  // the window Cd is read over
    WindowCriterion mean = criterion;         // only the window's mean is read
    mean.relative = 1;
    const WindowStatistics s = windowStatistics(v, mean);
    std::string key = c;
    for (char& ch : key) ch = (ch == '(' || ch == ')') ? '_' : char(std::tolower(ch));
    while (!key.empty() && key.back() == '_') key.pop_back();
    ev.diagnostics[key] = s.mean;
  }
  ev.diagnostics["wall_disturbance"] = wallDisturbance(workDir);
  ev.objectives["cd"] = stats.mean;
  ev.status = Evaluation::Status::Done;
  if (!stats.converged) {
    const std::string n = "Cd not converged after " + std::to_string(cd.size()) + " iterations (spread " +
                          fmt(100 * (stats.max - stats.min) / std::fabs(stats.mean), "%.2g") + "%, drift " +
                          fmt(100 * stats.drift / std::fabs(stats.mean), "%.2g") + "% over the last " +
                          std::to_string(stats.samples) + ")";
    ev.note = ev.note.empty() ? n : ev.note + "; " + n;
  }
  return finish();
}

OpenFoamDragEvaluator::OpenFoamDragEvaluator(OpenFoamOptions opt) : opt_(std::move(opt)) {}

std::string OpenFoamDragEvaluator::name() const {
  char re[32];
  std::snprintf(re, sizeof re, "%g", opt_.re);
  // The settings that change the number, so a run store refuses to mix meshes or solver settings.
  char rest[160];
  std::snprintf(rest, sizeof rest, ":mesh=%g/%d/%d/%d:domain=%g/%g/%g:it=%d", opt_.backgroundCells, opt_.surfaceLevel,
                opt_.wakeLevel, opt_.layers, opt_.domain.upstream, opt_.domain.downstream, opt_.domain.lateral,
                opt_.iterations);
  std::string n = std::string("openfoam:drag:re=") + re + (opt_.laminar ? ":laminar" : ":kOmegaSST") + rest;
  // The relaxed layer check changed the meshes' layers (docs/FLOW.md, "Repeatability"): named, so a store of
  // strict-check results (every mesh's before 2026-12-18, the coarse preset's before 2026-12-25) is not
  // resumed with it. The strict check keeps the names it always had.
  if (opt_.relaxedLayerQuality) n += ":layer_check=relaxed";
  // The window Cd is averaged over, and the criterion that decides where it is read, change the number: named
  // when not the defaults only, so default runs keep the names (and the stores keyed on them) they had.
  // SIMPLEC moves the Cd of the frames SIMPLE leaves unconverged: named, so stores of SIMPLE runs (the
  // names before 2026-12-24) are not resumed with it.
  if (opt_.simplec) n += ":simplec";
  if (opt_.placements > 1) n += ":placements=" + std::to_string(opt_.placements);
  const OpenFoamOptions d;
  if (opt_.featureAngle != d.featureAngle) n += ":feature_angle=" + std::to_string(opt_.featureAngle);
  if (opt_.averageWindow != d.averageWindow) n += ":avg=" + std::to_string(opt_.averageWindow);
  if (opt_.cdTolerance != d.cdTolerance) {
    char tol[32];
    std::snprintf(tol, sizeof tol, ":tol=%g", opt_.cdTolerance);
    n += tol;
  }
  return n;
}

double OpenFoamDragEvaluator::dragRepeatability(const OpenFoamOptions& o) {
  if (o.surfaceLevel <= 2) return o.relaxedLayerQuality ? kDragRepeatabilityCoarseRelaxed : kDragRepeatabilityCoarse;
  if (o.surfaceLevel >= 4) return kDragRepeatabilityFine;
  if (!o.simplec) return kDragRepeatabilitySimple;
  return o.placements == 3 ? kDragRepeatabilityPlaced3 : kDragRepeatability;
}

std::vector<std::string> meshPresetNames() { return {"default", "coarse", "fine"}; }

void applyMeshPreset(OpenFoamOptions& opt, const std::string& name) {
  const OpenFoamOptions d;
  opt.backgroundCells = d.backgroundCells;
  opt.relaxedLayerQuality = d.relaxedLayerQuality;
  if (name == "default") {
    opt.surfaceLevel = d.surfaceLevel;
    opt.wakeLevel = d.wakeLevel;
    opt.layers = d.layers;
  } else if (name == "coarse") {
    opt.surfaceLevel = 2;
    opt.wakeLevel = 1;
    opt.layers = 2;
  } else if (name == "fine") {
    opt.surfaceLevel = 4;
    opt.wakeLevel = 3;
    opt.layers = 4;
  } else {
    std::string list;
    for (const auto& n : meshPresetNames()) list += (list.empty() ? "" : ", ") + n;
    throw Error("mesh", "'" + name + "': unknown mesh preset (known: " + list + ")");
  }
}

Evaluation OpenFoamDragEvaluator::evaluate(const std::string& stlPath, const std::string& workDir, uint64_t) {
  return runPlacedDragCase(stlPath, workDir, opt_);
}

Evaluation OpenFoamDragEvaluator::evaluateFrom(const std::string& stlPath, const std::string& workDir, uint64_t,
                                               const StartHint& start) {
  return runPlacedDragCase(stlPath, workDir, opt_, start.caseDir);
}

DomainSizing sizeDomain(const std::vector<std::string>& stlPaths, const std::string& workDir, OpenFoamOptions opt,
                        double maxDisturbance, double growth, int rounds) {
  DomainSizing out;
  out.domain = opt.domain;
  for (int round = 0; round < std::max(rounds, 1); ++round) {
    out.rounds = round + 1;
    out.deficits.clear();
    bool allOk = true;
    for (size_t i = 0; i < stlPaths.size(); ++i) {
      const fs::path dir = fs::path(workDir) / ("size_" + std::to_string(i) + "_" + std::to_string(round));
      std::error_code ec;
      fs::remove_all(dir, ec);
      fs::create_directories(dir, ec);
      opt.domain = out.domain;
      const Evaluation e = runDragCase(stlPaths[i], dir.string(), opt);
      if (!e.ok()) {
        out.note = stlPaths[i] + ": " + e.reason;
        return out;
      }
      const double d = e.diagnostics.count("wall_disturbance") ? e.diagnostics.at("wall_disturbance") : -1;
      out.deficits.push_back(d);
      if (d < 0 || d > maxDisturbance) allOk = false;
    }
    if (allOk) {
      out.ok = true;
      return out;
    }
    if (round + 1 < rounds) out.domain.lateral *= growth;
  }
  out.note = "the wake still reaches the side walls after " + std::to_string(out.rounds) + " rounds";
  return out;
}

}  // namespace lm
