// Running a film-cooling case: mesh, solve (doubled once when the objectives have not settled), and the
// objectives and side figures of eq. 6 read back.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "foam_files.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluation_json.h"
#include "levelmorph/film_cooling.h"
#include "levelmorph/mesh_io.h"

namespace lm {

std::string filmCoolingControlDict(int endTime);  // film_cooling_case.cpp

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using foam::fmt;
using foam::readFile;

namespace {

constexpr double kPi = 3.14159265358979323846;

double lastOf(const std::vector<double>& v) { return v.empty() ? NAN : v.back(); }

// The flux of cp T + |U|^2 / 2 through a patch at the last iteration (J/s; inflow negative).
double enthalpyFlux(const std::string& dir, const std::string& patch) {
  const FieldValueTable t = readFieldValues(dir, "enthalpyFlux_" + patch);
  return kCpAir * lastOf(t.column("weightedSum(T)")) + 0.5 * lastOf(t.column("weightedSum(magSqr(U))"));
}

}  // namespace

void requireFilmCoolingTools(const FilmCoolingOptions& opt) {
  foam::requireTools({"blockMesh", "surfaceFeatureExtract", "snappyHexMesh", "topoSet", "createPatch", "checkMesh",
                      "setFields", "rhoSimpleFoam"},
                     opt.np, opt.foamDir);
}

Evaluation runFilmCoolingCase(const std::string& holePath, const std::string& workDir, const FilmCoolingOptions& given,
                              const std::string& startFrom) {
  // A target blowing ratio starts from the estimated plenum pressure (corrected after the first solve).
  FilmCoolingOptions opt = given;
  if (given.conditions.blowingRatio > 0)
    opt.conditions.plenumTotalPressure = plenumPressureForBlowingRatio(given, given.conditions.blowingRatio);
  Evaluation ev;
  ev.workDir = workDir;
  const auto t0 = Clock::now();
  foam::Pipeline pl{opt.timeoutSeconds, fs::path(workDir), t0, ev, {"WM_PROJECT_DIR=" + opt.foamDir}};
  auto finish = [&]() -> Evaluation {
    ev.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    foam::writeEvaluationFile(workDir, ev);
    return ev;
  };
  requireFilmCoolingTools(opt);  // a configuration problem: thrown, not a failed shape
  const FilmCoolingPlan plan = planFilmCooling(opt);

  TriMesh platePiece;
  try {
    platePiece = filmCoolingPlatePiece(readMesh(holePath), plan);
    foam::removePreviousRun(workDir);
    writeFilmCoolingCase(workDir, platePiece, opt, plan);
  } catch (const Error& e) {
    ev.reason = std::string("case set-up: ") + e.what();
    return finish();
  }

  // --- Mesh ---
  const auto tm = Clock::now();
  for (const auto& argv : std::vector<std::vector<std::string>>{{"blockMesh"},
                                                                {"surfaceFeatureExtract"},
                                                                {"snappyHexMesh", "-overwrite"},
                                                                {"topoSet"},
                                                                {"createPatch", "-overwrite"}})
    if (!pl.step(argv[0], argv)) return finish();
  const auto patches = parseBoundary(readFile(pl.dir / "constant/polyMesh/boundary"));
  auto faces = [&](const std::string& name) -> long {
    long n = 0;
    for (const auto& [p, f] : patches)
      if (p == name || (name == "plate" && p.rfind("plate", 0) == 0 && p != "plateUpstream" && p != "plateDownstream"))
        n += f;
    return n;
  };
  // snappyHexMesh keeps the cells connected to the channel: a plenum without faces means the hole does not
  // join it to the channel.
  for (const char* p : {"crossflowInlet", "outlet", "plenumInlet", "testSurface", "plate"})
    if (faces(p) == 0) {
      ev.reason = std::string("mesh: no faces on the ") + p + " patch" +
                  (std::string(p) == "plenumInlet" ? " (the hole does not join the plenum to the channel)" : "");
      return finish();
    }
  if (!pl.checkMesh()) return finish();
  pl.copyInitialFields();
  if (!pl.step("setFields", {"setFields"})) return finish();
  ev.diagnostics["seconds_mesh"] = std::chrono::duration<double>(Clock::now() - tm).count();

  // --- Warm start: the nearby solution's latest fields mapped onto this mesh (every film-cooling case has the
  // same patches). Only the exit part differs between frames of a path; the walls' conditions are this
  // case's own. A failed mapping puts the initial fields back and starts cold. By the nearest cell:
  // mapFields' default interpolation stopped with a floating-point exception (or a segmentation fault) in
  // alphat on the coarse preset's square hole mapped from the round one (2026-12-24).
  bool warm = false;
  if (!startFrom.empty() && opt.warmStart) {
    warm = pl.mapSolutionFrom(startFrom, "mapNearest");
    if (!warm) {
      pl.copyInitialFields();
      if (!pl.step("setFields", {"setFields"})) return finish();
    }
  }
  ev.diagnostics["warm_start"] = warm ? 1 : 0;

  // --- Solve, continued once to twice the iterations when eta or the mass flow has not settled ---
  const auto ts = Clock::now();
  const bool parallel = opt.np > 1;
  if (parallel && !pl.step("decomposePar", {"decomposePar", "-force"})) return finish();
  const double tHot = opt.conditions.crossflowTotalTemperature, tCold = opt.conditions.plenumTotalTemperature;
  std::vector<double> eta, mdot;
  WindowStatistics etaStats, mdotStats;
  WindowCriterion etaCriterion, mdotCriterion;
  etaCriterion.window = mdotCriterion.window = opt.averageWindow;
  etaCriterion.relative = mdotCriterion.relative = opt.tolerance;
  etaCriterion.drift = mdotCriterion.drift = opt.drift;
  etaCriterion.swing = mdotCriterion.swing = opt.swing;
  etaCriterion.absolute = opt.etaAbsoluteTolerance;
  // eq. 6 of an area-averaged wall temperature's history.
  auto etaHistory = [&](const std::string& functionObject) {
    std::vector<double> h;
    for (double T : readFieldValues(workDir, functionObject).column("areaAverage(T)"))
      h.push_back((tHot - T) / (tHot - tCold));
    return h;
  };
  auto readHistories = [&] {
    eta = etaHistory("wallTemperature");
    mdot.clear();
    for (double f : readFieldValues(workDir, "massFlux_plenumInlet").column("sum(phi)")) mdot.push_back(-f);
  };
  // While the solver runs: once both objectives have converged (and the floor is passed), it is told to
  // write and stop (controlDict is re-read at run time), rather than running out its iterations.
  bool stopped = false;
  const int coldFloor = std::min(opt.minIterations, opt.iterations);
  int floor = warm ? std::min(opt.warmMinIterations, opt.iterations) : coldFloor;
  ev.diagnostics["min_iterations"] = floor;
  size_t ran = 0;                // iterations the solver ran (the histories may end earlier)
  int endTime = opt.iterations;  // of the running round
  auto watch = [&] {
    if (stopped) return;
    readHistories();
    if (int(eta.size()) < floor) return;
    if (!windowStatistics(eta, etaCriterion).converged || !windowStatistics(mdot, mdotCriterion).converged) return;
    stopped = pl.requestWriteNow();
  };
  // One leg: from iteration `start` to start + iterations, continued once to start + 2 iterations when the
  // objectives have not settled. False (ev.reason filled) on a failed step or a diverged solution.
  auto solveLeg = [&](int start, const std::string& name) -> bool {
    endTime = start + opt.iterations;
    for (int round = 0; round < 2; ++round) {
      const std::string logName = round == 0 ? name : name + ".continued";
      stopped = false;
      if (!pl.step(logName, foam::Pipeline::solverCommand("rhoSimpleFoam", opt.np), nullptr, watch)) return false;
      const SolverReport s = parseSolverLog(readFile(pl.dir / ("log." + logName)));
      readHistories();
      if (eta.empty() || mdot.empty()) {
        ev.reason =
            "solver: no history of eta or the coolant mass flow (postProcessing/wallTemperature, "
            "massFlux_plenumInlet)";
        return false;
      }
      etaStats = windowStatistics(eta, etaCriterion);
      mdotStats = windowStatistics(mdot, mdotCriterion);
      if (s.nan || !etaStats.finite || !mdotStats.finite || std::isnan(s.maxInitialResidual)) {
        ev.reason =
            "solver diverged: NaN in the residuals or the objectives at iteration " + std::to_string(s.lastIteration);
        return false;
      }
      for (const auto& [f, v] : s.lastResiduals) ev.diagnostics["residual_" + f] = v;
      ran = eta.size();
      // Read where both criteria first held, whenever the watcher stopped the solver (where it stops
      // depends on the load; the objectives and the solution kept must not).
      const size_t n = firstConvergedCount({{&eta, etaCriterion}, {&mdot, mdotCriterion}}, floor);
      if (n > 0) {
        eta.resize(n);
        mdot.resize(n);
        etaStats = windowStatistics(eta, etaCriterion);
        mdotStats = windowStatistics(mdot, mdotCriterion);
      }
      pl.keepSolutionFor(n, endTime);
      const bool settled = etaStats.converged && mdotStats.converged;
      if (settled || !opt.doubleIfNotConverged || round == 1) return true;
      endTime = start + 2 * opt.iterations;
      try {
        foam::writeText(pl.dir / "system/controlDict", filmCoolingControlDict(endTime));
      } catch (const Error& e) {
        ev.reason = e.what();
        return false;
      }
    }
    return true;
  };
  if (!solveLeg(0, "rhoSimpleFoam")) return finish();

  // --- A target blowing ratio: the plenum pressure corrected until the measured M is within tolerance ---
  // Each correction solves again from the initial fields at the new pressure, on the same mesh, so the result
  // is the ordinary case at the recorded plenum pressure (its Allrun reruns it). A restart from the converged
  // fields with the pressure jumped, or ramped over 100 iterations, diverged at low M (tiny mesh, M 0.3 -> 0.5).
  auto crossflowInletFlow = [&] {
    return -lastOf(readFieldValues(workDir, "massFlux_crossflowInlet").column("sum(phi)"));
  };
  auto blowingRatioAt = [&](double mIn) {
    return (mdotStats.mean / (0.125 * kPi * plan.D * plan.D)) / (mIn / (plan.height * plan.halfPitch));
  };
  double p0 = opt.conditions.plenumTotalPressure;
  const double target = opt.conditions.blowingRatio;
  int corrections = 0;
  // The secant runs on log M against log x, x(p0) the ideal blowing ratio (Cd = 1): M = Cd x, and this hole's
  // Cd grows about as M^0.3 (measured 0.41 at M 0.30, 0.66 at 1.37), so M ~ x^1.5 is the first step's slope.
  std::vector<std::pair<double, double>> tried;  // (log x, log measured M)
  int iterationsBefore = 0;
  while (target > 0) {
    const double M = blowingRatioAt(crossflowInletFlow());
    tried.emplace_back(std::log(idealBlowingRatio(opt, p0)), std::log(M));
    ev.diagnostics["blowing_ratio_try" + std::to_string(corrections)] = M;
    if (std::fabs(M / target - 1) <= opt.blowingRatioTolerance) break;
    if (corrections == opt.maxPressureCorrections) {
      ev.note = "blowing ratio " + fmt(M, "%.3g") + " after " + std::to_string(corrections) +
                " plenum-pressure corrections (target " + fmt(target, "%.3g") + ")";
      break;
    }
    const auto [x1, m1] = tried.back();
    double slope = 1.5;
    if (tried.size() > 1) {
      const auto [x0, m0] = tried[tried.size() - 2];
      if (std::fabs(m1 - m0) > 1e-6 && std::fabs(x1 - x0) > 1e-9) slope = std::clamp((m1 - m0) / (x1 - x0), 0.5, 4.0);
    }
    const double x = std::exp(x1 + (std::log(target) - m1) / slope);
    iterationsBefore += int(ran);
    ++corrections;
    try {
      p0 = plenumPressureForBlowingRatio(opt, x, 1.0);
      opt.conditions.plenumTotalPressure = p0;
      const FilmCoolingPlan again = planFilmCooling(opt);
      writeFilmCoolingCase(workDir, platePiece, opt, again);
      // What the solve wrote goes (the mesh stays); its logs are kept as log.try<N>.*.
      std::error_code ec;
      std::vector<fs::path> entries;
      for (const auto& e : fs::directory_iterator(pl.dir, ec)) entries.push_back(e.path());
      for (const fs::path& e : entries) {
        const std::string n = e.filename().string();
        const bool time = foam::folderTime(n) > 0;
        if (time || n == "postProcessing" || n.rfind("processor", 0) == 0) fs::remove_all(e, ec);
        if (n.rfind("log.rhoSimpleFoam", 0) == 0)
          fs::rename(e, pl.dir / ("log.try" + std::to_string(corrections - 1) + n.substr(3)), ec);
      }
    } catch (const Error& e) {
      ev.reason = "blowing ratio " + fmt(target, "%.3g") + ": " + e.what();
      return finish();
    }
    pl.copyInitialFields();
    if (!pl.step("setFields", {"setFields"})) return finish();
    floor = coldFloor;  // from the initial fields
    ev.diagnostics["min_iterations"] = floor;
    if (parallel && !pl.step("decomposePar", {"decomposePar", "-force"})) return finish();
    if (!solveLeg(0, "rhoSimpleFoam")) return finish();
  }
  ev.diagnostics["plenum_total_pressure"] = p0;
  ev.diagnostics["iterations_all_tries"] = iterationsBefore + int(ran);
  ev.diagnostics["pressure_corrections"] = corrections;
  if (parallel && !pl.step("reconstructPar", {"reconstructPar", "-latestTime"})) return finish();
  ev.diagnostics["seconds_solve"] = std::chrono::duration<double>(Clock::now() - ts).count();
  ev.diagnostics["iterations"] = double(eta.size());
  ev.diagnostics["iterations_run"] = double(ran);
  const bool converged = etaStats.converged && mdotStats.converged;
  ev.diagnostics["converged"] = converged ? 1 : 0;
  ev.diagnostics["eta_spread"] = etaStats.max - etaStats.min;
  ev.diagnostics["mdot_spread"] = mdotStats.max - mdotStats.min;
  ev.diagnostics["eta_drift"] = etaStats.drift;
  ev.diagnostics["mdot_drift"] = mdotStats.drift;
  // eq. 6 on the plate upstream of the hole, over the objectives' window: an adiabatic wall under the hot
  // gas alone, at its recovery temperature, would read about 0.002; the solver's reads 0.0169 (coarse
  // preset, table 2), the offset every shape's eta carries where no coolant reaches (docs/FLOW.md, "The
  // adiabatic wall's temperature and the eta bound").
  if (std::vector<double> up = etaHistory("upstreamWallTemperature"); up.size() >= eta.size() && !eta.empty()) {
    up.resize(eta.size());
    ev.diagnostics["eta_upstream_plate"] = windowStatistics(up, etaCriterion).mean;
  }

  // --- The side figures ---
  const double mIn = crossflowInletFlow();
  const double mOut = lastOf(readFieldValues(workDir, "massFlux_outlet").column("sum(phi)"));
  // The balances are of the final fields (the last iteration run), like the inlet and outlet flows.
  const double mCool = -lastOf(readFieldValues(workDir, "massFlux_plenumInlet").column("sum(phi)"));
  ev.diagnostics["crossflow_mass_flow"] = mIn;
  ev.diagnostics["mass_imbalance"] = std::fabs(mIn + mCool - mOut) / (mIn + mCool);
  const double eIn = -(enthalpyFlux(workDir, "crossflowInlet") + enthalpyFlux(workDir, "plenumInlet"));
  const double eOut = enthalpyFlux(workDir, "outlet");
  ev.diagnostics["energy_imbalance"] = std::fabs(eIn - eOut) / eIn;
  const double M = blowingRatioAt(mIn), DR = plan.tInf / opt.conditions.plenumTotalTemperature;
  ev.diagnostics["blowing_ratio"] = M;
  ev.diagnostics["density_ratio"] = DR;
  ev.diagnostics["momentum_flux_ratio"] = M * M / DR;
  ev.diagnostics["velocity_ratio"] = M / DR;
  // Against the ideal jet at the plenum pressure the solution ran at.
  ev.diagnostics["discharge_coefficient"] = mdotStats.mean / planFilmCooling(opt).massFlowIdeal;
  ev.diagnostics["reynolds"] = mIn / (plan.height * plan.halfPitch) * plan.D / plan.muInf;

  // eta on every face of the test surface, at the last iteration: the extremes and the curves.
  try {
    std::string vtk;
    std::error_code ec;
    for (const auto& t : fs::directory_iterator(pl.dir / "postProcessing/wallSurface", ec))
      for (const auto& f : fs::directory_iterator(t.path(), ec))
        if (f.path().extension() == ".vtk" && (vtk.empty() || f.path().string() > vtk)) vtk = f.path().string();
    if (vtk.empty()) throw Error("postProcessing/wallSurface", "no sampled test surface was written");
    const EffectivenessProfile prof = effectiveness(readVtkSurface(vtk, "T"), plan, opt);
    ev.diagnostics["eta_min"] = prof.min;
    ev.diagnostics["eta_max"] = prof.max;
    ev.diagnostics["eta_last"] = prof.areaAverage;
    ev.diagnostics["test_area"] = prof.area;
    std::string csv = "x_over_d,eta_lateral,eta_centreline\n";
    for (size_t i = 0; i < prof.xOverD.size(); ++i)
      csv += fmt(prof.xOverD[i], "%.4g") + "," + fmt(prof.lateral[i], "%.6g") + "," + fmt(prof.centreline[i], "%.6g") +
             "\n";
    foam::writeText(pl.dir / "eta_profile.csv", csv);
  } catch (const Error& e) {
    ev.reason = std::string("post-processing: ") + e.what();
    return finish();
  }

  ev.objectives["eta"] = etaStats.mean;
  ev.objectives["mdot"] = mdotStats.mean;
  ev.status = Evaluation::Status::Done;
  if (!converged)
    ev.note += std::string(ev.note.empty() ? "" : "; ") + "not converged after " + std::to_string(eta.size()) +
               " iterations (over the last " + std::to_string(etaStats.samples) + ": eta spread " +
               fmt(etaStats.max - etaStats.min, "%.2g") + ", drift " + fmt(etaStats.drift, "%.2g") +
               "; mass flow spread " + fmt(100 * (mdotStats.max - mdotStats.min) / std::fabs(mdotStats.mean), "%.2g") +
               "%, drift " + fmt(100 * mdotStats.drift / std::fabs(mdotStats.mean), "%.2g") + "%)";
  return finish();
}

FilmCoolingEvaluator::FilmCoolingEvaluator(FilmCoolingOptions opt) : opt_(std::move(opt)) {
  (void)planFilmCooling(opt_);  // a bad setting is a configuration error, reported once
}

std::string FilmCoolingEvaluator::name() const {
  const FilmCoolingGeometry& g = opt_.geometry;
  const FilmCoolingConditions& c = opt_.conditions;
  const FilmCoolingMesh& m = opt_.mesh;
  char s[320];
  // The settings that change the numbers, so a run store refuses to mix them.
  std::snprintf(s, sizeof s,
                "openfoam:film-cooling:D=%g:a=%g:L=%g:P=%g:Tc=%g/%g:pt=%g/%g:re=%g:mesh=%g/%d/%g/%d/%d/%d:it=%d",
                g.diameter, g.inclinationDeg, g.lengthOverD, g.pitchOverD, c.crossflowTotalTemperature,
                c.plenumTotalTemperature, c.crossflowTotalPressure, c.plenumTotalPressure, c.reynolds, m.cellsPerD,
                m.channelCellsY, m.wallGrading, m.surfaceLevel, m.jetLevel, m.holeLayers, opt_.iterations);
  // The outlet set below the mainstream's static pressure by the coolant's mass (planFilmCooling) changed
  // every case's numbers: named, so stores of the earlier outlet (at the mainstream's pressure) are not resumed.
  std::string n = std::string(s) + ":outlet=mixed";
  // The jet box's extent, the feature edges' level, the near-field box and a target blowing ratio are named only when
  // they differ from the defaults, so older stores match.
  const FilmCoolingMesh d;
  if (m.jetLength != d.jetLength || m.jetHeight != d.jetHeight)
    n += ":jet=" + fmt(m.jetLength, "%g") + "/" + fmt(m.jetHeight, "%g");
  if (m.featureLevel > m.surfaceLevel) n += ":feature=" + std::to_string(m.featureLevel);
  if (m.nearLevel > m.jetLevel)
    n += ":near=" + std::to_string(m.nearLevel) + "/" + fmt(m.nearLength, "%g") + "/" + fmt(m.nearHeight, "%g");
  if (m.lateralSplits > 0)
    n += ":lateral=" + std::to_string(m.lateralSplits) + "/" + fmt(m.lateralLength, "%g") + "/" +
         fmt(m.lateralHeight, "%g") + "/" + fmt(m.lateralWidth, "%g");
  // The window criterion decides where the objectives are read: named when not the defaults.
  const FilmCoolingOptions o;
  if (opt_.averageWindow != o.averageWindow) n += ":avg=" + std::to_string(opt_.averageWindow);
  if (opt_.tolerance != o.tolerance || opt_.etaAbsoluteTolerance != o.etaAbsoluteTolerance)
    n += ":tol=" + fmt(opt_.tolerance, "%g") + "/" + fmt(opt_.etaAbsoluteTolerance, "%g");
  // Named whenever on (the default), so that stores of runs read by the band alone are not resumed with it.
  if (opt_.swing != 1) n += ":swing=" + fmt(opt_.swing, "%g");
  // SIMPLEC's numbers are not SIMPLE's (eta up to 1.5 % apart where both converge, 3.7 % where SIMPLE
  // circles): named, so a store of SIMPLE runs is not resumed with it.
  if (opt_.simplec) n += ":simplec";
  // A target blowing ratio replaces the given plenum pressure.
  if (c.blowingRatio > 0) n += ":M=" + fmt(c.blowingRatio, "%g");
  return n;
}

Evaluation FilmCoolingEvaluator::evaluate(const std::string& stlPath, const std::string& workDir, uint64_t) {
  return runFilmCoolingCase(stlPath, workDir, opt_);
}

Evaluation FilmCoolingEvaluator::evaluateFrom(const std::string& stlPath, const std::string& workDir, uint64_t,
                                              const StartHint& start) {
  return runFilmCoolingCase(stlPath, workDir, opt_, start.caseDir);
}

}  // namespace lm
