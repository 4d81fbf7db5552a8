// The drag evaluation averaged over placements of the flow mesh (OpenFoamOptions::placements).
//
// On the default mesh the flow mesh's sub-cell position alone spreads a shape's Cd by about 6 % (docs/FLOW.md,
// "The flow mesh alone moved"): where a front or a shoulder falls among the castellated and snapped cells.
// Two shapes closer than that are not told apart. The mean over K placements 1/K of a surface cell apart
// samples that position: with the STL fixed, four placements spread 1.5-2.0 % where one spread 5.6-6.0 %;
// with the shape moved and rasterised again (whose own sampling averaging cannot remove), three spread at
// most 3.5 % where one spread 5.7 % (docs/FLOW.md, "Averaging over placements"). Each placement is an
// ordinary case of its own; placement j > 0 starts from placement j - 1's fields (the same shape: the warm
// floor), so K placements cost about one cold run plus K - 1 warm ones (three: 1.7-2.0x the iterations).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>

#include "foam_files.h"
#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/openfoam.h"

namespace lm {

namespace fs = std::filesystem;

namespace {

// How each diagnostic of the placements combines into the evaluation's: the costs add up, the worst of a
// quality measure is kept, and what belongs to the start (the hint is placement 0's) is placement 0's.
// Everything else (cells, cl, cs, residuals) is the mean.
const std::set<std::string> kSummed = {"iterations", "iterations_run", "seconds_mesh", "seconds_solve", "seconds_map"};
const std::set<std::string> kLeast = {"layer_coverage", "layer_extruded_percent", "converged", "cd_min"};
const std::set<std::string> kMost = {"wall_disturbance", "cd_drift",      "cd_std",
                                     "cd_max",           "max_non_ortho", "max_skewness"};
const std::set<std::string> kFirst = {"warm_start", "min_iterations", "stopped_early", "frontal_area",
                                      "ref_area",   "ref_length",     "blockage"};

// One surface cell of the flow mesh around this body: the offsets' unit (planCase's background cell, halved
// surfaceLevel times). 0 when the STL cannot be read: placement 0 then fails with the reader's reason.
double surfaceCell(const std::string& stlPath, const OpenFoamOptions& opt) {
  try {
    const double L = readMesh(stlPath).bounds().maxExtent();
    return L / opt.backgroundCells / std::ldexp(1.0, opt.surfaceLevel);
  } catch (const Error&) {
    return 0;
  }
}

// Placement 0 is the evaluation's own case (the one a warm start of the next shape maps from, and the one
// case.foam opens); the others lie under placements/.
fs::path placementDir(const std::string& workDir, int j) {
  return j == 0 ? fs::path(workDir) : fs::path(workDir) / "placements" / std::to_string(j);
}

}  // namespace

// planCase puts the body's front on a cell face. Half a cell from there a flat face normal to the flow passes
// through the cells' centres, and the axial cylinder rasterised at the workflows' 0.01 voxels reads 3-5 %
// low there and normal on either side (docs/FLOW.md, "Averaging over placements"; at 0.005 voxels it does
// not). So no placement lies there: j/K for odd K (placement 0 is the plain case), (j + 1/2)/K for even K.
double placementPhase(int j, int placements) { return (j + (placements % 2 == 0 ? 0.5 : 0.0)) / placements; }

Evaluation runPlacedDragCase(const std::string& stlPath, const std::string& workDir, const OpenFoamOptions& opt,
                             const std::string& startFrom) {
  checkOpenFoamOptions(opt);
  const int K = opt.placements;
  if (K <= 1) return runDragCase(stlPath, workDir, opt, startFrom);
  const auto t0 = std::chrono::steady_clock::now();
  const double cell = surfaceCell(stlPath, opt);
  std::vector<Evaluation> runs;
  Evaluation ev;
  ev.workDir = workDir;
  for (int j = 0; j < K; ++j) {
    OpenFoamOptions o = opt;
    const double d = -cell * placementPhase(j, K);  // upstream and towards -y, -z: the body stays, the cells move
    o.meshOffset = {opt.meshOffset.x + d, opt.meshOffset.y + d, opt.meshOffset.z + d};
    o.timeoutSeconds =
        opt.timeoutSeconds - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const fs::path dir = placementDir(workDir, j);
    std::error_code ec;
    fs::create_directories(dir, ec);
    Evaluation e;
    if (!(o.timeoutSeconds > 0)) {
      e.reason = "timeout: no time left for this placement";
    } else {
      e = runDragCase(stlPath, dir.string(), o, j == 0 ? startFrom : placementDir(workDir, j - 1).string());
    }
    if (j == 0) {
      ev.startedFrom = e.startedFrom;
      ev.diagnostics = e.diagnostics;
    }
    if (!e.note.empty()) ev.note += (ev.note.empty() ? "" : "; ") + ("placement " + std::to_string(j) + ": " + e.note);
    if (!e.ok()) {
      ev.reason = "placement " + std::to_string(j) + " of " + std::to_string(K) + ": " + e.reason;
      break;
    }
    runs.push_back(std::move(e));
  }
  ev.diagnostics["placements"] = K;
  for (size_t j = 0; j < runs.size(); ++j)
    ev.diagnostics["cd_placement_" + std::to_string(j)] = runs[j].objectives.at("cd");
  if (int(runs.size()) == K) {
    std::set<std::string> keys;
    for (const Evaluation& e : runs)
      for (const auto& [k, v] : e.diagnostics) keys.insert(k);
    for (const std::string& k : keys) {
      if (kFirst.count(k)) continue;
      std::vector<double> v;
      for (const Evaluation& e : runs)
        if (e.diagnostics.count(k)) v.push_back(e.diagnostics.at(k));
      double r = 0;
      if (kLeast.count(k)) {
        r = *std::min_element(v.begin(), v.end());
      } else if (kMost.count(k)) {
        r = *std::max_element(v.begin(), v.end());
      } else {
        for (double x : v) r += x;
        if (!kSummed.count(k)) r /= double(v.size());
      }
      ev.diagnostics[k] = r;
    }
    double mean = 0, lo = INFINITY, hi = -INFINITY;
    for (const Evaluation& e : runs) {
      const double cd = e.objectives.at("cd");
      mean += cd / K;
      lo = std::min(lo, cd);
      hi = std::max(hi, cd);
    }
    ev.objectives["cd"] = mean;
    // The placements' own spread: this shape's mesh noise, seen per evaluation.
    ev.diagnostics["cd_placement_spread"] = (hi - lo) / std::fabs(mean);
    ev.status = Evaluation::Status::Done;
  }
  ev.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  foam::writeEvaluationFile(workDir, ev);
  return ev;
}

}  // namespace lm
