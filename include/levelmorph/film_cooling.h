// Film-cooling holes (GT2018-76862, "Gas turbine film cooling holes", figures 15-19, table 2): the domain,
// the parent hole shapes, an OpenFOAM compressible RANS case for one hole shape, and the evaluator that
// scores it by adiabatic effectiveness (eq. 6) and coolant mass flow.
//
// Coordinates, in metres: x streamwise, y normal to the plate (the plate's hot face is y = 0, the
// cross-flow channel is y > 0, the plenum is below y = -t), z across the row of holes. The hole's axis lies
// in the x-y plane, inclined `inclinationDeg` to the plate and pointing downstream; its exit centre on y = 0
// is the origin. The half model (figure 15) spans z in [0, P/2]: a symmetry plane through the hole centre
// (z = 0) and one at half pitch (a row of holes).
//
// A *hole shape* is a closed solid that pierces the plate (an STL, or a Solid): the fluid passage through the
// plate is the plate minus the hole. Only the part of it inside the plate matters; it is used as if it were
// mirror symmetric about z = 0 (the half model sees z >= 0). The plenum, the channel and the plate outside
// the hole's column stay fixed for every shape, so all shapes share one background mesh.
//
// See docs/FLOW.md ("The film-cooling case") for each setting and where its value comes from.
#pragma once
#include <string>
#include <vector>

#include "levelmorph/evaluate.h"
#include "levelmorph/solid.h"
#include "levelmorph/trimesh.h"

namespace lm {

/// @brief The domain, in multiples of the hole diameter D unless stated.
struct FilmCoolingGeometry {
  double diameter = 1e-3;      // D [m]: with table 2's pressures, Re_D = 1e4 gives U_inf ~ 200 m/s (Ma 0.25)
  double inclinationDeg = 35;  // hole axis to the plate (the paper's figure 15; Sinha et al. 1991)
  double lengthOverD = 3.5;    // hole length along its axis, L/D; plate thickness t = L sin(inclination)
  double pitchOverD = 3;       // P/D: the half model is P/2 wide
  double upstream = 10;        // cross-flow inlet this far upstream of the exit centre
  double downstream = 25;      // outlet this far downstream of the exit's trailing edge
  double channelHeight = 5;    // cross-flow channel height above the plate (its top is a slip plane)
  double plenumHeight = 3;     // plenum depth below the plate; its inlet is the bottom face
  double columnMargin = 1;     // the hole's column reaches this far beyond the round hole's ends, in x
  double plenumMargin = 2;     // the plenum reaches this far beyond the column, in x
  double exitFraction = 0.5;   // the morphed exit part: this fraction of the plate thickness, from y = 0 down
  double testLength = 15;      // the test surface: 0 <= x/D <= testLength from the trailing edge
};

/// @brief Table 2 of the seed, and the turbulence at the inlets.
struct FilmCoolingConditions {
  double crossflowTotalTemperature = 1600;   // K
  double crossflowTotalPressure = 13.128e5;  // Pa
  double plenumTotalTemperature = 700;       // K
  double plenumTotalPressure = 13.44e5;      // Pa
  double reynolds = 1e4;                     // mainstream rho U D / mu: sets the outlet static pressure
  double turbulenceIntensity = 0.01;         // both inlets
  double viscosityRatio = 10;                // nut / nu at the inlets, sets omega
  // > 0: a target blowing ratio M. The plenum total pressure is then estimated from it (the value above is
  // not used) and corrected after the solve until the measured M is within blowingRatioTolerance.
  double blowingRatio = 0;
};

/// @brief The mesh settings (background blocks and snappyHexMesh refinement).
struct FilmCoolingMesh {
  double cellsPerD = 4;    // background cells across D in x and z (and in the hole's column)
  int channelCellsY = 14;  // background cells across the channel height, graded towards the plate
  double wallGrading = 8;  // last / first cell height of the channel's y grading
  int surfaceLevel = 2;    // snappyHexMesh level at the hole's surfaces (cell D / (cellsPerD * 2^level))
  // Level at the plate piece's feature edges (the exit and inlet rims, where the hole's wall meets the plate's
  // faces), which snappyHexMesh snaps to explicitly. Only when featureLevel > surfaceLevel; otherwise the
  // edges get surfaceLevel. 3 (D/32 at the rim, the plate piece's own lattice): with the edges at the
  // surface's level 2 the round hole moved by a third of a surface cell scored eta -13 % and +11 %, at level 3
  // -3.1 % and -1.3 %, for 6 % more cells (docs/FLOW.md, "Mesh levels and repeatability").
  int featureLevel = 3;
  int jetLevel = 1;       // level of the box along the jet (exit to x/D = jetLength)
  double jetLength = 16;  // jet box from the column's start to this far past the trailing edge (the test
                          // surface and 1 D more: a coarser mesh from x/D = 8 on lifted eta there by 12%)
  double jetHeight = 1;   // jet box height above the plate, in D
  int holeLayers = 0;     // boundary layers on the hole's walls (0: wall functions only)
  // A finer box over the exit's near field, where the coarse meshes differ most (eta at x/D < 5): from the
  // column's start to nearLength D past the trailing edge, nearHeight D high. Only when nearLevel > jetLevel.
  // 2 (D/16 at 4/D): with the rim at level 3 it brought the coarse preset's eta from 0.1213 to 0.0888, 2.0 %
  // from the 6/D mesh's 0.0906 (34 % without it), and the hole moved by a third of a surface cell scored
  // +1.4 % and -4.0 % (docs/FLOW.md, "Mesh levels and repeatability").
  int nearLevel = 2;
  double nearLength = 5;
  double nearHeight = 0.5;
  // The exit's near field split lateralSplits more times across the row (z only: snappyHexMesh's directional
  // refinement of the cells at the near-field box's level, the jet box's where that is off): from 1.5 D
  // upstream of the exit centre (past the triangle's vertex, 1.36 D) to lateralLength D past the trailing
  // edge, lateralHeight D high. Every level was short of lateral resolution over the exit: one split raised
  // the round hole's eta at table 2 by 39 % on the coarse preset, 23 % on medium and 14 % on fine (a split
  // in y: nothing), two on the coarse preset by 58 %, to 0.158 (docs/FLOW.md, "The exit's lateral
  // resolution"). 2 (D/64 across the row at 4/D); 0: off.
  int lateralSplits = 2;
  double lateralLength = 3;
  double lateralHeight = 0.25;
  // The box's reach across the row from the centre plane, in D (to the half-pitch plane where that is
  // nearer): past the widest parent's exit (the triangle's half-width 0.67 D). Split twice up to the
  // half-pitch plane, snapping left faces of skewness 14 along it on the plate (checkMesh fails); stopped
  // at 1 D they pass and eta moved by 0.2 % (docs/FLOW.md, "Two splits across the row").
  double lateralWidth = 1;
};

/// @brief Applies named settings: "tiny" (a few thousand cells, for the quick tests), "coarse" (this
/// machine, 2 cores), "medium" and "fine" (the coarse preset at 1.5x and 2x the cells across D: 0.53 M and
/// 1.27 M cells on the round hole, the paper's 1.2 M; for Slurm + MPI, and the grid study's levels).
/// @param mesh  the settings to change
/// @param name  the preset
/// @throw lm::Error ("mesh") for an unknown name, naming the known presets
void applyFilmCoolingPreset(FilmCoolingMesh& mesh, const std::string& name);
/// @brief The names applyFilmCoolingPreset() accepts.
std::vector<std::string> filmCoolingPresetNames();

/// @brief Everything a film-cooling evaluation is set up from: domain, conditions, mesh and solver.
struct FilmCoolingOptions {
  FilmCoolingGeometry geometry;
  FilmCoolingConditions conditions;
  FilmCoolingMesh mesh;
  int iterations = 1000;    // rhoSimpleFoam iterations (the paper: at most 1000, doubled when unconverged)
  int minIterations = 300;  // the solver stops once the objectives have converged, but not before this
  // Warm start: an evaluation given a StartHint (evaluate.h; the previous frame on a morph path) maps that
  // case's converged fields onto its own mesh (mapFields -consistent) and starts from them, with this floor:
  // the window's 200 samples, which the criterion needs anyway. Off: hints are ignored, every run starts
  // cold. A target blowing ratio's pressure corrections start cold (see runFilmCoolingCase).
  int warmMinIterations = 200;
  bool warmStart = true;
  bool doubleIfNotConverged = true;
  // SIMPLEC (true) or SIMPLE with under-relaxation (false, the cases before 2026-12-24). SIMPLEC converges
  // where SIMPLE circles (the square parent) in 1.5-1.7x fewer iterations; the two differ by up to ~1.5 %
  // in eta even where both converge (U's relaxation enters the face fluxes) (docs/FLOW.md, "SIMPLEC").
  bool simplec = true;
  int averageWindow = 200;  // the objectives are averaged over the last this many iterations
  // The window criterion (openfoam.h's WindowCriterion) of both objectives: converged when each one's band over
  // the window, max - min, is within `tolerance` of its mean, or for eta within `etaAbsoluteTolerance` if
  // that is larger, and the window's half means differ by at most `drift` of that band. eta's noise does not
  // scale with eta: on the coarse preset it swings by about 0.003 (3 K of wall temperature) at eta 0.05 and
  // at 0.17 alike, so 1 % of eta held the low-eta frames of the paper's run unconverged for 2000 iterations
  // (docs/FLOW.md, "An absolute band for eta").
  double tolerance = 0.01;
  double etaAbsoluteTolerance = 0.005;  // 4.5 K of the 900 K between the hot gas and the coolant
  double drift = 0.25;
  // The window's band accepted as a multiple of the allowance where its half means agree within drift x
  // allowance (WindowCriterion::swing). With the exit split across the row the coarse square swings by
  // 0.009-0.011 with a period of 60-80 iterations while its window mean stays within 0.2227-0.2238 from
  // iteration 300 to 580; by the band alone it did not converge (with one split it ran to the ceiling of
  // 2,000) (docs/FLOW.md, "Objectives and what is recorded with them"). 2.5: a band of up to 0.0125 in eta,
  // the mean settled within 0.00125.
  double swing = 2.5;
  double blowingRatioTolerance = 0.03;  // |M / target - 1| accepted for a target blowing ratio
  int maxPressureCorrections = 3;       // plenum-pressure corrections (restarts) towards a target M
  int np = 1;                           // MPI ranks (decomposePar hierarchical; 1 = serial)
  double timeoutSeconds = 3600;         // whole evaluation; the process group is killed past it
  std::string foamDir = "/usr/share/openfoam";
};

/// @brief The hole parents of the paper, of equal area pi D^2 / 4 in their cross-section.
/// @param g         the domain
/// @param shape     "circle", "square" or "triangle" (equilateral, a vertex pointing upstream, its base at
///                  the trailing edge)
/// @param exitOnly  true: the shape is that cross-section in the exit part only and round below it (the
///                  metering part), as the parents of the optimisation are; false: the whole hole has
///                  that cross-section
/// @throw lm::Error ("shape") for another name, and as the Solid factories do for a dimension that is
/// not a positive finite number
Solid filmCoolingHole(const FilmCoolingGeometry& g, const std::string& shape, bool exitOnly = true);
/// @brief The names filmCoolingHole() accepts.
std::vector<std::string> filmCoolingHoleShapes();
/// @brief The morphed region (figure 15, red): the exit part of the plate inside the hole's column, for
/// MorphOptions::region.
Solid filmCoolingRegion(const FilmCoolingGeometry& g);

/// @brief Every number the case is built from, derived once from the options.
struct FilmCoolingPlan {
  double D = 0, t = 0, sinA = 0, cosA = 0;
  double xTrailing = 0;       // x of the round exit's trailing edge (x/D = 0 of the test surface)
  double x0 = 0, x1 = 0;      // channel inlet and outlet
  double colA = 0, colB = 0;  // the hole's column
  double xTestEnd = 0;        // end of the test surface
  double halfPitch = 0, height = 0, plenumDepth = 0;
  double plenumA = 0, plenumB = 0;  // the plenum's extent in x (beyond the column)
  // Mainstream from the cross-flow totals and Re (isentropic): the state wanted at the cross-flow inlet.
  double machInf = 0, uInf = 0, tInf = 0, pInf = 0, rhoInf = 0, muInf = 0;
  // Ideal jet (plenum totals expanded to pInf), for the estimates of k and omega at the plenum inlet.
  double uJetIdeal = 0, rhoJetIdeal = 0, massFlowIdeal = 0;  // mass flow of the half hole, kg/s
  // The outlet's static pressure: below pInf by what the coolant's mass adds to the channel's flow (1D
  // mixing of the two streams, planFilmCooling), so the cross-flow inlet runs at Re.
  double pOutlet = 0;
  double coolantFlowPlanned = 0;  // the coolant's mass flow that balance assumes (half hole), kg/s
  double plenumInletVelocity = 0;
  int cellsX[4] = {0, 0, 0, 0};  // channel blocks: upstream, column, test surface, downstream
  int cellsXPlenum[2] = {0, 0};  // plenum blocks upstream and downstream of the column
  int cellsZ = 0, cellsYChannel = 0, cellsYColumn = 0, cellsYPlenum = 0;
  double h = 0;             // background cell size in x and z
  double wallGradingY = 1;  // channel cells: last / first height (towards the plate)
};

constexpr double kGasConstantAir = 287.05;  // J/(kg K)
constexpr double kGammaAir = 1.4;
constexpr double kCpAir = kGammaAir * kGasConstantAir / (kGammaAir - 1);  // 1004.7 J/(kg K), constant
// The discharge coefficient the outlet's plan assumes for the coolant's flow where no blowing ratio is the
// target: the round hole's measured 0.66 at table 2 (docs/FLOW.md); 0.55-0.85 would move Re by about 2 %.
constexpr double kPlannedDischarge = 0.66;
/// @brief Sutherland's law for air (As = 1.458e-6 kg/(m s K^0.5), Ts = 110.4 K), as the case's
/// thermophysics.
/// @param temperature  in K
/// @return the dynamic viscosity, kg/(m s)
double sutherlandViscosity(double temperature);

/// @brief Derives the plan (extents, mainstream, ideal jet, cell counts) from the options.
/// @throw lm::Error naming the field for an inconsistent or out-of-range geometry, condition, mesh or
/// solver setting (e.g. "inclination", "pitch", "cells_per_d", "iterations", "reynolds" for a
/// transonic mainstream)
FilmCoolingPlan planFilmCooling(const FilmCoolingOptions& opt);

/// @brief The plenum total pressure that gives blowing ratio M = rho_c U_c / (rho_inf U_inf) for a hole
/// of discharge coefficient `cd` (the plenum's totals expanded isentropically to the outlet pressure),
/// the other settings as in `opt`. An estimate for choosing a pressure: the case reports the M it gets.
/// @throw lm::Error ("blowing_ratio") for M <= 0 (or not finite) or one beyond a choked jet
double plenumPressureForBlowingRatio(const FilmCoolingOptions& opt, double blowingRatio, double cd = 0.7);
/// @brief The blowing ratio of an ideal jet (Cd = 1) from plenum total pressure `p0`, the inverse of the
/// above.
double idealBlowingRatio(const FilmCoolingOptions& opt, double p0);

/// @brief The surface snappyHexMesh carves the hole's column with: the plate inside the column (slightly
/// wider in x and z) minus the hole, rasterised on a lattice of D / `voxelsPerD` and extracted. Its top
/// and bottom faces lie exactly on the plate's faces.
/// @param hole        the hole shape
/// @param plan        from planFilmCooling()
/// @param voxelsPerD  the lattice's resolution
/// @throw lm::Error ("hole") when the hole has no triangles, does not cross both faces of the plate,
/// leaves the column inside the plate, reaches the half-pitch plane, or the piece comes out empty
TriMesh filmCoolingPlatePiece(const TriMesh& hole, const FilmCoolingPlan& plan, int voxelsPerD = 32);

/// @brief Writes the whole case into `dir`: constant/triSurface/plate.stl, system/*, constant/*, 0.orig/*,
/// Allrun, Allclean, case.foam and levelmorph_case.json (the plan and options).
/// @throw lm::Error when the case folder cannot be created or a file cannot be written
void writeFilmCoolingCase(const std::string& dir, const TriMesh& platePiece, const FilmCoolingOptions& opt,
                          const FilmCoolingPlan& plan);

// --- Reading the results ---

/// @brief surfaceFieldValue's output (postProcessing/<name>/<start>/surfaceFieldValue.dat, restarts
/// appended): the columns by header name, e.g. "areaAverage(T)" or "sum(phi)".
struct FieldValueTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  /// @brief The values of one column, in row order; empty when there is no such column.
  std::vector<double> column(const std::string& name) const;
};
/// @brief Parses one surfaceFieldValue.dat; the last "# Time ..." comment line names the columns.
FieldValueTable parseFieldValueDat(const std::string& text);
/// @brief Reads every surfaceFieldValue .dat of function object `name` in `caseDir`, in start-time order,
/// keeping each time once (a restart's rows after the previous file's last time).
FieldValueTable readFieldValues(const std::string& caseDir, const std::string& name);

/// @brief A sampled surface: faces with their centres, areas, values and corners. Effectiveness on the
/// test surface comes from one of wall temperatures (faces with their T): the area average, the
/// laterally averaged and centreline eta against x/D, and the extremes.
struct SurfaceFaces {
  std::vector<Vec3> centres;
  std::vector<double> areas, values;
  std::vector<std::vector<Vec3>> polygons;  // each face's corners (for pictures)
};
/// @brief Reads legacy-VTK polydata (POINTS, POLYGONS, a CELL_DATA scalar field) as the `surfaces`
/// function object writes it.
/// @param path   the .vtk file
/// @param field  the cell-data field to read as the faces' values
/// @throw lm::Error(path, ...) when the file cannot be read or is not such a file
SurfaceFaces readVtkSurface(const std::string& path, const std::string& field);
/// @brief The effectiveness over the test surface: area average, extremes, and curves against x/D.
struct EffectivenessProfile {
  double areaAverage = 0, min = 0, max = 0;  // over 0 <= x/D <= testLength
  double area = 0;
  std::vector<double> xOverD, lateral, centreline;  // bins of width binOverD
};
/// @brief eta = (T_inf,0 - T_w) / (T_inf,0 - T_c,0) (eq. 6, total temperatures of table 2) on the test
/// surface's faces.
/// @param wallT     the sampled wall temperatures
/// @param plan      from planFilmCooling()
/// @param opt       the options the case ran with
/// @param binOverD  the width of the x/D bins of the curves
/// @throw lm::Error ("test surface") when no sampled face lies on the test surface
EffectivenessProfile effectiveness(const SurfaceFaces& wallT, const FilmCoolingPlan& plan,
                                   const FilmCoolingOptions& opt, double binOverD = 0.5);

/// @brief Writes the hole shape's case and runs it: objectives {"eta", "mdot"} (area-averaged effectiveness
/// over the test surface, coolant mass flow through the half hole in kg/s); diagnostics: blowing_ratio,
/// density_ratio, momentum_flux_ratio, velocity_ratio, discharge_coefficient, reynolds, mass_imbalance,
/// energy_imbalance, eta_min, eta_max, cells, iterations, converged, seconds_mesh, seconds_solve,
/// warm_start, min_iterations; the eta(x/D) curves in eta_profile.csv of the work folder. A hole that cannot
/// be set up, meshed, solved or post-processed is a Failed evaluation with its reason.
/// @param holePath   the hole shape (a mesh file)
/// @param workDir    the case folder
/// @param opt        the settings
/// @param startFrom  a finished case folder of this evaluator (only read) to start from when opt.warmStart;
///                   empty: cold. A warm start that fails is a note, and the case starts cold.
/// @throw lm::Error for a configuration problem: a missing OpenFOAM program (see
/// requireFilmCoolingTools()), a bad setting (as planFilmCooling() and, for a target blowing ratio,
/// plenumPressureForBlowingRatio() throw)
Evaluation runFilmCoolingCase(const std::string& holePath, const std::string& workDir, const FilmCoolingOptions& opt,
                              const std::string& startFrom = "");

/// @brief Checks that the programs the case needs are installed (scripts/setup installs them).
/// @throw lm::Error ("openfoam") when a program is not on PATH or foamDir has no etc/controlDict
void requireFilmCoolingTools(const FilmCoolingOptions& opt);

/// @brief The film-cooling evaluator: runFilmCoolingCase() per shape.
class FilmCoolingEvaluator : public Evaluator {
 public:
  /// @throw lm::Error as planFilmCooling() does for a bad setting (a configuration error, reported once)
  explicit FilmCoolingEvaluator(FilmCoolingOptions opt = {});
  /// @brief "openfoam:film-cooling:..." with the settings that change the numbers, so a run store refuses
  /// to mix them.
  std::string name() const override;
  std::vector<std::string> objectiveNames() const override { return {"eta", "mdot"}; }
  Evaluation evaluate(const std::string& stlPath, const std::string& workDir, uint64_t seed) override;
  /// @brief As evaluate(), starting from start.caseDir's solution when options().warmStart.
  Evaluation evaluateFrom(const std::string& stlPath, const std::string& workDir, uint64_t seed,
                          const StartHint& start) override;
  bool takesStartHints() const override { return opt_.warmStart; }
  /// @brief The objectives' measured spread on the coarse preset (docs/FLOW.md, "Two splits across the
  /// row"): the round hole moved by a third of a surface cell (-0.023 D and +0.037 D in x) scored eta
  /// +4.2 % and -7.1 % and mdot -0.5 % and -0.3 % with the exit split twice across the row; +1.4 % and
  /// -4.0 % without the split (but 41 % under the converged level), -13 % and +11 % with the rim at the
  /// surface's level 2 and no near-field box. At table 2's conditions (the jet near lift-off).
  double repeatability(const std::string& objective) const override {
    return objective == "eta" ? kEtaRepeatability : objective == "mdot" ? kMassFlowRepeatability : 0;
  }
  static constexpr double kEtaRepeatability = 0.071, kMassFlowRepeatability = 0.005;
  const FilmCoolingOptions& options() const { return opt_; }

 private:
  FilmCoolingOptions opt_;
};

}  // namespace lm
