#include "cli_common.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>

#include "levelmorph/error.h"

namespace lm::cli {

SdfGrid loadGrid(const std::string& input, const LatticeOptions& lattice, const ProgressFn& progress) {
  if (!isSolidSpec(input) && isGridFile(input)) return readGrid(input);
  const Solid s = loadSolid(input);
  try {
    return rasterise(s, lattice, progress);
  } catch (const Error& e) {
    // Name the input the user gave, not the library's generic "mesh".
    if (e.source() == "mesh") throw Error(input, e.problem());
    throw;
  }
}

CLI::Validator numberIn(double lo, double hi, bool aboveLo) {
  char want[96];
  if (hi == std::numeric_limits<double>::max())
    std::snprintf(want, sizeof want, "a finite number %s %g", aboveLo ? "above" : "of at least", lo);
  else
    std::snprintf(want, sizeof want, "a number from %g to %g", lo, hi);
  const std::string wanted = want;
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || *end != '\0') return "'" + text + "' is not a number";
        if (!std::isfinite(v) || (aboveLo ? !(v > lo) : !(v >= lo)) || !(v <= hi))
          return "must be " + wanted + " (got '" + text + "')";
        return {};
      },
      wanted, "");
}

CLI::Validator positiveNumber() { return numberIn(0, std::numeric_limits<double>::max(), true); }
CLI::Validator nonNegativeNumber() { return numberIn(0, std::numeric_limits<double>::max()); }

void addLatticeOptions(CLI::App& cmd, LatticeOptions& opt) {
  auto* res = cmd.add_option("--res", opt.resolution, "voxels across the bounding box (default 100, the paper's 1/100)")
                  ->check(CLI::Range(2, 1 << 20));
  cmd.add_option("--voxel", opt.voxel, "voxel size in world units (overrides --res)")
      ->check(positiveNumber())
      ->excludes(res);
  cmd.add_option("--band", opt.bandwidth, "narrow-band half-width in voxels (default 3)")->check(numberIn(1.0, 64.0));
}

void addLatticeAnchor(CLI::App& cmd, LatticeOptions& opt) {
  // A lambda option: CLI11 fills a vector of three, and the lattice keeps a Vec3.
  cmd.add_option_function<std::vector<double>>(
         "--anchor",
         [&opt](const std::vector<double>& v) {
           opt.anchor = Vec3{v[0], v[1], v[2]};
         },
         "X,Y,Z: the lattice holds this world point as a sample (default: centred on the shape, so a moved shape "
         "is sampled exactly as before); for sub-voxel repeatability studies")
      ->delimiter(',')
      ->expected(3);
}

ProgressFn progressPrinter(bool quiet) {
  if (quiet) return {};
  const bool tty = isatty(STDERR_FILENO);
  auto last = std::make_shared<int>(-1);
  return [tty, last](std::string_view stage, double f) {
    const int pct = int(f * 100 + 0.5);
    if (tty) {
      std::fprintf(stderr, "\r%-10.*s %3d%%", int(stage.size()), stage.data(), pct);
      if (pct >= 100) std::fputc('\n', stderr);
      std::fflush(stderr);
    } else if (pct / 25 != *last / 25 || pct >= 100) {
      std::fprintf(stderr, "%.*s: %d%%\n", int(stage.size()), stage.data(), pct);
    }
    *last = pct >= 100 ? -1 : pct;
  };
}

void checkOutput(const std::string& path, const std::vector<std::string>& extensions) {
  const std::string e = fileExtension(path);
  if (std::find(extensions.begin(), extensions.end(), e) == extensions.end()) {
    std::string list;
    for (const auto& x : extensions) list += (list.empty() ? "" : ", ") + x;
    throw Error(path, "unknown output format '" + e + "'; use " + list);
  }
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (!dir.empty() && !std::filesystem::is_directory(dir))
    throw Error(path, "cannot write: directory '" + dir.string() + "' does not exist");
}

// "tx,ty,tz[,rx,ry,rz[,s]]": scale, then rotation (degrees, about x, y, z), then translation.
Similarity parsePlacement(const std::string& text, const std::string& option) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(tok, &used));
      if (used != tok.size()) throw std::invalid_argument(tok);
    } catch (const std::exception&) {
      throw Error(option, "'" + tok + "' is not a number; expected tx,ty,tz[,rx,ry,rz[,scale]]");
    }
  }
  if (v.size() != 3 && v.size() != 6 && v.size() != 7)
    throw Error(option, "expected 3, 6 or 7 numbers (tx,ty,tz[,rx,ry,rz[,scale]]), got " + std::to_string(v.size()));
  if (v.size() == 7 && !(v[6] > 0)) throw Error(option, "scale must be positive");
  Similarity s = Similarity::scaling(v.size() == 7 ? v[6] : 1.0);
  if (v.size() >= 6) s = s.then(Similarity::rotationDeg({v[3], v[4], v[5]}));
  return s.then(Similarity::translation({v[0], v[1], v[2]}));
}

void addFlowMeshOptions(CLI::App& cmd, OpenFoamOptions& of, std::string& preset) {
  std::string names;
  for (const auto& n : meshPresetNames()) names += (names.empty() ? "" : ", ") + n;
  std::vector<std::string> presets = meshPresetNames();
  for (const auto& n : filmCoolingPresetNames())
    if (std::find(presets.begin(), presets.end(), n) == presets.end()) presets.push_back(n);
  cmd.add_option("--mesh", preset,
                 "openfoam: mesh preset; drag (" + names +
                     "): default: surface level 3, wake 2, 3 layers; coarse: level 2, wake 1, 2 layers (6-8k cells); "
                     "film-cooling: tiny, coarse (default, ~150k cells), medium (~0.53M), fine (~1.27M, for a cluster)")
      ->check(CLI::IsMember(presets));
  cmd.add_option("--background-cells", of.backgroundCells, "openfoam: blockMesh cells across the body (default 2)")
      ->check(numberIn(2.0, 1000.0));
  cmd.add_option("--surface-level", of.surfaceLevel, "openfoam: snappyHexMesh level at the body (default 3: L/16)")
      ->check(CLI::Range(0, 10));
  cmd.add_option("--wake-level", of.wakeLevel, "openfoam: refinement level in the wake box (default 2)")
      ->check(CLI::Range(0, 10));
  cmd.add_option("--layers", of.layers, "openfoam: boundary layers on the body (default 3)")->check(CLI::Range(0, 50));
  cmd.add_option("--feature-angle", of.featureAngle,
                 "openfoam drag: surfaceFeatureExtract's included angle, degrees: edges whose faces meet at less "
                 "than this are snapped as features (default 150)")
      ->check(CLI::Range(0, 180));
  cmd.add_option("--upstream", of.domain.upstream, "openfoam: inlet distance in body sizes (default 3.5)")
      ->check(positiveNumber());
  cmd.add_option("--downstream", of.domain.downstream, "openfoam: outlet distance in body sizes (default 7.5)")
      ->check(positiveNumber());
  cmd.add_option("--lateral", of.domain.lateral, "openfoam: side-wall distance in body sizes (default 2.5)")
      ->check(positiveNumber());
  // When to stop (docs/FLOW.md, "Stopping on convergence"): shared by every subcommand with mesh options.
  cmd.add_option("--min-iterations", of.minIterations,
                 "openfoam: the floor of iterations before a run may stop on convergence (drag: default 300 from "
                 "uniform fields; film-cooling: its own floor)")
      ->check(CLI::Range(0, 1000000));
  cmd.add_option("--warm-min-iterations", of.warmMinIterations,
                 "openfoam: the floor of a warm start (fields mapped from a nearby solution; drag default 100, "
                 "film-cooling 200)")
      ->check(CLI::Range(0, 1000000));
  cmd.add_option("--placements", of.placements,
                 "openfoam drag: Cd is the mean over this many placements of the flow mesh, 1/N of a surface cell "
                 "apart, none half a cell from the plain case (default 1; docs/FLOW.md, \"Averaging over placements\")")
      ->check(CLI::Range(1, 64));
  cmd.add_flag_function(
      "--fixed-iterations", [&of](int64_t) { of.stopWhenConverged = false; },
      "openfoam drag: run every solve to --iterations (doubled once when unsettled) instead of stopping once Cd "
      "has converged");
  cmd.add_flag_function(
      "--cold-start", [&of](int64_t) { of.warmStart = false; },
      "openfoam: start every solve from uniform fields, never from a nearby shape's solution (by default a "
      "frame starts from the previous frame's, docs/FLOW.md)");
  cmd.add_flag_function(
      "--simple", [&of](int64_t) { of.simplec = false; },
      "openfoam: SIMPLE with under-relaxation instead of SIMPLEC (both cases; the cases before 2026-12-24)");
}

FlagNames evaluatorFlags(const std::string& resolutionFlag) {
  return {{"kind", "--solver"},
          {"case", "--case"},
          {"objectives", "--objective"},
          {"reference", "--reference"},
          {"resolution", resolutionFlag},
          {"command", "--command"},
          {"timeout_seconds", "--timeout"},
          {"re", "--re"},
          {"iterations", "--iterations"},
          {"average_window", "--average"},
          {"min_iterations", "--min-iterations"},
          {"warm_min_iterations", "--warm-min-iterations"},
          {"placements", "--placements"},
          {"np", "--np"},
          {"ref_area", "--ref-area"},
          {"ref_length", "--ref-length"},
          {"mesh", "--mesh"},
          {"background_cells", "--background-cells"},
          {"surface_level", "--surface-level"},
          {"wake_level", "--wake-level"},
          {"layers", "--layers"},
          {"feature_angle", "--feature-angle"},
          {"domain.upstream", "--upstream"},
          {"domain.downstream", "--downstream"},
          {"domain.lateral", "--lateral"},
          {"reynolds", "--re"},
          {"blowing_ratio", "--blowing-ratio"},
          {"plenum_total_pressure", "--plenum-pressure"},
          {"diameter", "--diameter"},
          {"inclination", "--inclination"},
          {"length", "--hole-length"},
          {"pitch", "--pitch"}};
}

FlagNames latticeFlags() {
  return {{"resolution", "--res"}, {"voxel", "--voxel"}, {"band", "--band"}, {"anchor", "--anchor"}};
}

FlagNames morphFlags() {
  FlagNames f = latticeFlags();
  f.insert({{"frames", "--frames"},
            {"tolerance", "--tolerance"},
            {"max_time", "--max-time"},
            {"max_steps", "--max-steps"},
            {"cfl", "--cfl"},
            {"reinit_every", "--reinit-every"},
            {"output.dir", "-o"},
            {"placement", "--place-target"}});  // how B is placed: morph() needs A and B to overlap
  return f;
}

FlagNames optimizeFlags() {
  FlagNames f = evaluatorFlags("--eval-res");
  f.insert({{"run_dir", "-o"},
            {"threshold", "--threshold"},
            {"frames", "--frames"},
            {"max_generations", "--max-generations"},
            {"tie_tolerance", "--tie-tolerance"}});
  return f;
}

// The preset first, then only the mesh flags that were given, as the API does with its options: a preset
// field without a flag (the layer check, relaxedLayerQuality) reaches evaluate and optimize unlisted.
void applyFlowMeshOptions(const CLI::App& cmd, OpenFoamOptions& of, const std::string& preset) {
  if (preset.empty()) return;
  const OpenFoamOptions given = of;  // CLI11 wrote the flags' values into it
  applyMeshPreset(of, preset);
  if (cmd.count("--background-cells")) of.backgroundCells = given.backgroundCells;
  if (cmd.count("--surface-level")) of.surfaceLevel = given.surfaceLevel;
  if (cmd.count("--wake-level")) of.wakeLevel = given.wakeLevel;
  if (cmd.count("--layers")) of.layers = given.layers;
}

void addFilmCoolingOptions(CLI::App& cmd, FilmCoolingArgs& a) {
  cmd.add_option("--blowing-ratio", a.blowingRatio,
                 "film-cooling: run at this blowing ratio: the plenum's total pressure is estimated, then corrected "
                 "after the solve until the measured M is within 3%")
      ->check(positiveNumber());
  cmd.add_option("--plenum-pressure", a.fc.conditions.plenumTotalPressure,
                 "film-cooling: plenum total pressure, Pa (default 13.44e5, table 2)")
      ->check(positiveNumber());
  cmd.add_option("--diameter", a.fc.geometry.diameter, "film-cooling: hole diameter D, m (default 1e-3)")
      ->check(positiveNumber());
  cmd.add_option("--inclination", a.fc.geometry.inclinationDeg, "film-cooling: hole axis to the plate, degrees (35)")
      ->check(CLI::Range(10.0, 90.0));
  cmd.add_option("--hole-length", a.fc.geometry.lengthOverD, "film-cooling: hole length L/D along its axis (3.5)")
      ->check(positiveNumber());
  cmd.add_option("--pitch", a.fc.geometry.pitchOverD, "film-cooling: hole pitch P/D (3)")->check(positiveNumber());
}

FilmCoolingOptions filmCoolingFromFlags(const CLI::App& cmd, const FilmCoolingArgs& a, const OpenFoamOptions& of,
                                        const std::string& preset) {
  FilmCoolingOptions fc = a.fc;
  if (!preset.empty()) applyFilmCoolingPreset(fc.mesh, preset);
  if (cmd.count("--re")) fc.conditions.reynolds = of.re;
  if (cmd.count("--iterations")) fc.iterations = of.iterations;
  if (cmd.count("--average")) fc.averageWindow = of.averageWindow;
  if (cmd.count("--min-iterations")) fc.minIterations = of.minIterations;
  if (cmd.count("--warm-min-iterations")) fc.warmMinIterations = of.warmMinIterations;
  if (cmd.count("--cold-start")) fc.warmStart = false;
  if (cmd.count("--simple")) fc.simplec = false;
  if (cmd.count("--fixed-iterations")) throw Error("--fixed-iterations", "belongs to the drag case");
  if (cmd.count("--placements")) throw Error("--placements", "belongs to the drag case");
  if (cmd.count("--np")) fc.np = of.np;
  if (a.blowingRatio > 0) {
    if (cmd.count("--plenum-pressure")) throw Error("--blowing-ratio", "give it or --plenum-pressure, not both");
    fc.conditions.blowingRatio = a.blowingRatio;
  }
  return fc;
}

}  // namespace lm::cli
