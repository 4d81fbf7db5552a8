// OpenFOAM back end: external-aerodynamics drag of one shape (a watertight STL), as an lm::Evaluator.
//
// For each shape a complete, ordinary OpenFOAM (v1912, Debian's package) case is written into the work
// folder: blockMesh background box sized from the body, snappyHexMesh with surface and wake refinement and
// boundary layers, simpleFoam (k-omega SST, or laminar) with inlet / outlet / slip side walls and the
// forceCoeffs function object, and an `Allrun` script that reruns it by hand. The flow is along +x; the
// shape is used where it lies (levelmorph's frames keep the world placement of the morph).
//
// Failures are data: a mesh of the wrong region (snappyHexMesh exits 0 but the inlet has no faces), a
// failed checkMesh, a diverged solver (signal 8, NaN, exploding residuals) or a timeout (the process group
// is killed) give Evaluation::Status::Failed with the reason; the case folder is always kept.
//
// See docs/FLOW.md for the case layout, the mesh and solver settings, validation and run times.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "levelmorph/evaluate.h"
#include "levelmorph/trimesh.h"

namespace lm {

// The box around the body, in multiples of the body size L (the largest extent of its bounding box).
struct DomainOptions {
  double upstream = 3.5;    // inlet this many L before the body's front
  double downstream = 7.5;  // outlet this many L behind the body's back
  double lateral = 2.5;     // each side wall this many L from the body's side (y and z)
};

struct OpenFoamOptions {
  // Physics. Velocity is 1 along +x; nu = U * refLength / re.
  double re = 1e4;
  bool laminar = false;  // laminar simpleFoam (low Re); otherwise RANS k-omega SST
  double turbulenceIntensity = 0.01;
  double viscosityRatio = 10;  // nut / nu at the inlet, sets omega
  double refArea = 0;          // 0: frontal (projected on the y-z plane) area of the body
  double refLength = 0;        // 0: the larger of the body's y and z extents (the sphere's diameter)

  // Domain and mesh.
  DomainOptions domain;
  double backgroundCells = 2;  // blockMesh cells across L (at least 2)
  int surfaceLevel = 3;        // snappyHexMesh refinement level at the body (cell L / (bg * 2^level))
  int wakeLevel = 2;           // refinement level of the wake box
  double wakeLength = 3;       // wake box length behind the body, in L
  double wakeWidth = 1.5;      // wake box width, in multiples of the body's lateral extent
  int layers = 3;              // boundary layers on the body
  double layerExpansion = 1.2;
  double finalLayerThickness = 0.5;  // relative to the local cell size
  // Layers judged by the relaxed mesh quality from their first iteration (snapping keeps the strict one):
  // on the default mesh layer coverage went from 63-89 % to at least 98 % (docs/FLOW.md, "Repeatability").
  // On the coarse mesh the strict check kept 74-96 % of the demo's shape's layers, depending on where it
  // lay, and Cd followed the coverage: a 20.7 % spread over sub-cell moves, against 6.2 % relaxed, and a
  // ranking of the demo's twelve best shapes unrelated to the default mesh's (Spearman -0.15; relaxed 0.50).
  // Relaxed reads streamlined shapes higher there (about 28 % above the default mesh, strict 12 %): a bias
  // every shape shares, where the strict check's was a different one for each.
  bool relaxedLayerQuality = true;
  int featureAngle = 150;              // surfaceFeatureExtract included angle (edges of a cube are snapped)
  std::optional<Vec3> locationInMesh;  // override the point snappyHexMesh keeps (tests: a wrong region)
  // Cd is the mean over this many placements of the flow mesh, placement j moved placementPhase(j, K) of a
  // surface cell upstream and towards -y and -z (the body stays where it is; runPlacedDragCase). On the default mesh
  // the flow mesh's sub-cell position alone spreads Cd by 6 % (docs/FLOW.md, "The flow mesh alone moved"):
  // the mean over placements is what a shape's Cd is, not where its features fall among the cells.
  int placements = 1;
  // The flow mesh (every background cell face, the kept point) moved by this vector, the body fixed: one
  // placement. Not a spec field: runPlacedDragCase sets it per placement.
  Vec3 meshOffset{0, 0, 0};

  // Solver.
  int iterations = 400;              // simpleFoam iterations: the ceiling
  bool doubleIfNotConverged = true;  // a non-converged run continues to twice the iterations, once
  // Stop on convergence: while simpleFoam runs, the Cd history is checked (four times a second) and the
  // solver is told to write and stop once the window criterion below holds and the floor of iterations
  // has run. Off: every run goes to `iterations` (and the doubling round), as before.
  bool stopWhenConverged = true;
  // The floors, from docs/FLOW.md's floor studies (default mesh, the triad's 21 frames): from uniform fields
  // the window criterion first holds at 174-352 iterations, and read there Cd is up to 0.53 % off the
  // 400-iteration value (at 300: 0.38 %); from mapped fields a stop past the window alone is as close to
  // the cold Cd as one past 125 or 150 iterations (0.31 % at most), so a warm start needs only the window.
  int minIterations = 300;      // the floor of a cold start (uniform fields)
  int warmMinIterations = 100;  // the floor of a warm start (mapped fields): the window (averageWindow)
  // Warm start: an evaluation given a StartHint (evaluate.h) maps that case's converged fields onto its own
  // mesh (mapFields -consistent) and starts from them. Off: hints are ignored, every run starts cold.
  bool warmStart = true;
  int averageWindow = 100;    // Cd is averaged over the last this many iterations
  double cdTolerance = 0.02;  // converged when (max - min) / |mean| of Cd over the window is below this
  double cdDrift = 0.25;      // ... and the window's half means differ by at most this fraction of that band
  // name() names averageWindow and cdTolerance when they differ from these defaults (they define the number
  // returned); the drift check, the floors, stopping and warm starts move a converged result only within
  // cdTolerance, so a store's results stay valid across them and a run resumes with other floors.
  // SIMPLEC (p unrelaxed; relaxP unused) or SIMPLE. On the default mesh SIMPLEC settles where SIMPLE drifts
  // or circles, on the same Cd where both converge: the axial cylinder's window over iterations 201-300 is
  // 0.3 % from its settled Cd against SIMPLE's 4.1 %, and a cone-to-cube frame that SIMPLE leaves swinging by
  // 8 % settles by 300. U, k and omega stay at 0.7: at 0.8 and 0.9 Cd swung by 11 and 17 % (docs/FLOW.md).
  bool simplec = true;
  double relaxU = 0.7, relaxP = 0.3, relaxTurbulence = 0.7;
  int np = 1;  // MPI ranks for simpleFoam (decomposePar hierarchical; 1 = serial)

  // Running.
  double timeoutSeconds = 3600;                 // whole evaluation (mesh + solve); the process group is killed past it
  std::string foamDir = "/usr/share/openfoam";  // WM_PROJECT_DIR (Debian's package)
};

/// @brief Checks the settings that would make a case impossible; planCase() and makeEvaluator() call it, so a
///        bad setting is refused before any shape is meshed.
/// @throw lm::Error naming the field as the evaluator spec's JSON spells it: "re", "iterations", "np",
///        "background_cells", "average_window", "surface_level", "wake_level", "layers", "domain.upstream",
///        "domain.downstream", "domain.lateral", "timeout_seconds", "min_iterations", "warm_min_iterations",
///        "cd_tolerance", "cd_drift".
void checkOpenFoamOptions(const OpenFoamOptions& opt);

// Named mesh settings, for a quick choice of resolution (the individual options still override them):
//   "default": the validated mesh (background L/2, surface level 3 = L/16, wake level 2, 3 layers; 17-23k
//              cells for a unit sphere or cube, docs/FLOW.md);
//   "coarse":  surface level 2 (L/8), wake level 1, 2 layers: 6-8k cells, 8-10 s per k-omega SST run of 300
//              iterations on one core; Cd within a few per cent of the default mesh on a sphere and a cube;
//   "fine":    surface level 4 (L/32), wake level 3, 4 layers: the third level of a grid convergence study
//              (grid_study.h), one refinement above the default everywhere the default refines.
// Only the mesh fields (backgroundCells, surfaceLevel, wakeLevel, layers) are set. Throws lm::Error naming
// the known presets for another name.
void applyMeshPreset(OpenFoamOptions& opt, const std::string& name);
std::vector<std::string> meshPresetNames();

// What the case is built from: the body's bounds and the numbers derived from them.
struct CasePlan {
  BBox body, domain;
  double bodySize = 0;     // L
  double frontalArea = 0;  // projected on the y-z plane
  double refArea = 0, refLength = 0, nu = 0;
  double backgroundCell = 0;
  int cells[3] = {0, 0, 0};  // blockMesh divisions
  Vec3 locationInMesh;
  BBox wakeBox;
  double blockage = 0;  // frontal area / inlet area
};

// Area of the body's shadow on the y-z plane (rasterised at `pixels` across its larger extent).
double frontalArea(const TriMesh& mesh, int pixels = 1024);

CasePlan planCase(const TriMesh& body, const OpenFoamOptions& opt);

// Writes the whole case into `dir` (created if missing): constant/triSurface/body.stl, system/*,
// constant/*, 0/*, Allrun, Allclean, and levelmorph_case.json (the plan and options).
void writeCase(const std::string& dir, const TriMesh& body, const OpenFoamOptions& opt, const CasePlan& plan);

// --- Log and result parsers (plain text in, numbers out; unit tested on canned logs) ---

struct CheckMeshReport {
  bool parsed = false;   // the log reached its end ("End")
  bool ok = false;       // "Mesh OK."
  int failedChecks = 0;  // "Failed N mesh checks."
  long cells = 0, faces = 0, points = 0;
  double maxNonOrtho = 0, maxSkewness = 0, maxAspectRatio = 0;
  std::vector<std::string> errors;  // the "***" lines
};
CheckMeshReport parseCheckMesh(const std::string& log);

struct LayerPatch {
  std::string patch;
  long faces = 0;
  double layers = 0;  // average layers
  double thicknessPercent = 0;
};
struct SnappyReport {
  bool finished = false;  // "Finished meshing" / "End"
  long cells = 0;         // final "Layer mesh : cells:" or "Snapped mesh : cells:"
  std::vector<LayerPatch> layerPatches;
  double extrudedPercent = -1;  // last "Extruding N out of M faces (x%)"
};
SnappyReport parseSnappyLog(const std::string& log);
// Average layers / requested layers over all layered patches (face weighted), 0..1; -1 when unknown.
double layerCoverage(const SnappyReport& r, int requestedLayers);

struct SolverReport {
  int lastIteration = 0;                                      // last "Time = N"
  bool finished = false;                                      // "End" reached
  bool floatingPointException = false;                        // sigFpe trace / "Floating point exception"
  bool nan = false;                                           // a nan residual
  double maxInitialResidual = 0;                              // over the last iteration's fields
  std::vector<std::pair<std::string, double>> lastResiduals;  // field -> initial residual, last iteration
};
SolverReport parseSolverLog(const std::string& log);

// forceCoeffs' coefficient.dat: the time column and the columns by header name.
struct CoefficientTable {
  std::vector<std::string> columns;  // e.g. Time Cd Cs Cl ...
  std::vector<std::vector<double>> rows;
  std::vector<double> column(const std::string& name) const;  // empty when absent
};
CoefficientTable parseCoefficientDat(const std::string& text);
// All postProcessing/forceCoeffs/<start>/coefficient*.dat of a case, in time order (restarts appended).
CoefficientTable readForceCoeffs(const std::string& caseDir);

// The window criterion that judges every objective's history (the paper: averaged over the last iterations,
// converged when it no longer moves). Over the last `window` samples the history is converged when
//  - its band is narrow: max - min <= allowance = max(relative |mean|, absolute), and
//  - it has no trend: the means of the window's two halves differ by at most drift * allowance.
// The band alone passes a steady drift just under it (the axial cylinder's Cd fell 1.5 % per 100 iterations
// when the band accepted it, and settled 1.4 % lower; docs/FLOW.md, "Stopping on a drifting mean"). The
// absolute term is for an objective whose noise does not scale with its value: a film's eta swings by
// about 0.003 (3 K of wall temperature) whether eta is 0.05 or 0.17.
struct WindowCriterion {
  int window = 100;
  double relative = 0.02;
  double absolute = 0;
  double drift = 0.25;
  // The band accepted, as a multiple of the allowance, while the half means stay within drift x allowance:
  // an iterate that swings steadily about a settled mean (a limit cycle of the SIMPLE iteration) is read
  // at that mean. A trend cannot pass this way: a line's half means are half its span apart. 1: the band
  // must be within the allowance itself.
  double swing = 1;
  double allowance(double mean) const;
};

struct WindowStatistics {
  double mean = 0, min = 0, max = 0, stddev = 0;
  double drift = 0;  // |mean of the window's second half - mean of its first half|
  int samples = 0;
  bool converged = false;  // the criterion holds and the window is full
  bool finite = true;
};
WindowStatistics windowStatistics(const std::vector<double>& history, const WindowCriterion& c);
// Cd's criterion from the drag options.
WindowCriterion dragCriterion(const OpenFoamOptions& opt);
// One history and the criterion it is judged by.
struct JudgedHistory {
  const std::vector<double>* values;
  WindowCriterion criterion;
};
// The smallest n >= floor for which every history's criterion holds on its first n samples (0 when it never
// does). A run stopped on convergence is read at n, not where the solver happened to stop: the watcher polls
// four times a second, so where it stops depends on the machine's load, and the result must not.
size_t firstConvergedCount(const std::vector<JudgedHistory>& histories, int floor);

// Number of faces of each patch in constant/polyMesh/boundary text.
std::vector<std::pair<std::string, long>> parseBoundary(const std::string& text);

// Largest disturbance |U - U_inf| / |U_inf| sampled along the four side walls from the body to the outlet
// (the "sets" function object writes them at the last time): the wake's deficit and the blockage's
// speed-up both count. -1 when the samples are missing.
double wallDisturbance(const std::string& caseDir);

// --- Running ---

struct ProcessResult {
  int exitCode = -1;  // when it exited normally
  int signal = 0;     // when it was killed by a signal (8 = SIGFPE: OpenFOAM's divergence trap)
  bool timedOut = false;
  bool started = true;
  double seconds = 0;
};
// Runs argv in `cwd` in its own process group, stdout+stderr to `logPath`, killing the group past
// `timeoutSeconds` (SIGTERM, then SIGKILL). `env` adds NAME=value entries. `watch`, when given, is called
// four times a second while the process runs (e.g. to stop a solver whose objectives have converged).
ProcessResult runProcess(const std::vector<std::string>& argv, const std::string& cwd, const std::string& logPath,
                         double timeoutSeconds, const std::vector<std::string>& env = {},
                         const std::function<void()>& watch = {});

// Writes the case for `stlPath` into `workDir` and runs it: the drag evaluation. objectives: {"cd"};
// diagnostics: cd_std, cd_min, cd_max, cl, cells, layer_coverage, iterations, converged, frontal_area,
// ref_area, ref_length, blockage, seconds_mesh, seconds_solve, wall_disturbance, warm_start (1 when the
// solve started from `startFrom`'s mapped fields), min_iterations (the floor that applied), stopped_early
// (1 when stopped on convergence before the ceiling), seconds_map.
// `startFrom` (empty: cold): the folder of a converged drag case of a nearby shape on the same domain
// settings; its latest fields are mapped onto this case's mesh (log.mapFields) and the evaluation's
// startedFrom names it. A mapping that fails is not a failure: the run starts cold and the note says why.
Evaluation runDragCase(const std::string& stlPath, const std::string& workDir, const OpenFoamOptions& opt,
                       const std::string& startFrom = {});

// runDragCase over opt.placements placements of the flow mesh (1: runDragCase itself). Placement j's mesh is
// moved placementPhase(j, K) of a surface cell upstream and towards -y and -z; placement 0 is the case in
// workDir (the one a warm start maps from), placement j > 0 is workDir/placements/<j>, started from placement
// j - 1's fields. objectives: {"cd"}, the placements' mean. diagnostics: runDragCase's, combined (iterations and
// seconds summed, layer_coverage and converged the least, wall_disturbance the most, warm_start placement
// 0's, the rest the mean), plus placements, cd_placement_<j> and cd_placement_spread ((max - min) / mean).
// A failed placement fails the evaluation, its reason prefixed "placement j of K: ".
// The fraction of a surface cell placement j of K is moved by: j/K for odd K, (j + 1/2)/K for even K, so no
// placement puts a front that planCase put on a cell face half a cell on, through the cells' centres.
double placementPhase(int j, int placements);
Evaluation runPlacedDragCase(const std::string& stlPath, const std::string& workDir, const OpenFoamOptions& opt,
                             const std::string& startFrom = {});

class OpenFoamDragEvaluator : public Evaluator {
 public:
  explicit OpenFoamDragEvaluator(OpenFoamOptions opt = {});
  std::string name() const override;
  std::vector<std::string> objectiveNames() const override { return {"cd"}; }
  Evaluation evaluate(const std::string& stlPath, const std::string& workDir, uint64_t seed) override;
  // Warm start from start.caseDir when opt.warmStart (runDragCase's startFrom).
  Evaluation evaluateFrom(const std::string& stlPath, const std::string& workDir, uint64_t seed,
                          const StartHint& start) override;
  bool takesStartHints() const override { return opt_.warmStart; }
  // Measured (docs/FLOW.md, "Repeatability", bench/drag_repeatability.py): the same shape moved by 0, 1/8,
  // ..., 7/8 of a surface cell against the flow mesh and rasterised again, the spread (max - min) / mean of Cd,
  // the largest over the sphere, the cube, the axial cylinder and the demo's best shape (the fine mesh: the
  // cylinder and the demo's). Two shapes closer than that are not told apart by the mesh they were meshed on.
  double repeatability(const std::string& objective) const override {
    return objective == "cd" ? dragRepeatability(opt_) : 0;
  }
  // By the mesh: surface level 2 (coarse; 7.2 %, the sphere; 20.7 % with the strict layer check, which gives
  // the demo's shape 74-96 % of its layers depending on its position), 3 (default; 5.7 %, the axial
  // cylinder with its flat front through the surface cells' centres, the demo's shape 5.7 %), 4 and finer
  // (fine; 6.5 %). SIMPLE on the default mesh: 6.2 % (three offsets, 2026-12-18: not measured since). The
  // default mesh with Cd averaged over three placements of the flow mesh: 3.5 % (the cylinder; the demo's
  // shape 3.0 %, the cube 1.7 %, the sphere 0.7 %). Other placement counts are not measured: they keep the
  // one placement's figure.
  static double dragRepeatability(const OpenFoamOptions& o);
  static constexpr double kDragRepeatabilityCoarse = 0.207, kDragRepeatabilityCoarseRelaxed = 0.072,
                          kDragRepeatability = 0.057, kDragRepeatabilityFine = 0.065, kDragRepeatabilitySimple = 0.062,
                          kDragRepeatabilityPlaced3 = 0.035;
  const OpenFoamOptions& options() const { return opt_; }

 private:
  OpenFoamOptions opt_;
};

// The paper's domain sizing: simulate the end shapes (e.g. the first and last frame of a morph, or the
// bulkiest parent) and enlarge the lateral extent by `growth` until the flow disturbance at every side wall
// (wallDisturbance) is below `maxDisturbance` (at most `rounds` rounds). Returns the domain to use for
// every frame; each trial case is kept under workDir/size_<shape>_<round>.
struct DomainSizing {
  DomainOptions domain;
  std::vector<double> deficits;  // last wall disturbance per shape
  int rounds = 0;
  bool ok = false;  // every disturbance below the limit
  std::string note;
};
DomainSizing sizeDomain(const std::vector<std::string>& stlPaths, const std::string& workDir, OpenFoamOptions opt,
                        double maxDisturbance = 0.03, double growth = 1.5, int rounds = 3);

// Throws lm::Error when the OpenFOAM binaries are not installed (scripts/setup installs them).
void requireOpenFoam(const OpenFoamOptions& opt);

}  // namespace lm
