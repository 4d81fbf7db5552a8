// Internal to the flow layer: what every OpenFOAM case writer and runner shares. Dictionary text
// (numbers, vectors, the FoamFile header), atomic case files, reading logs, and the pipeline that runs one
// OpenFOAM program after another within an evaluation's time limit, turning failures into reasons.
#pragma once
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "levelmorph/evaluate.h"
#include "levelmorph/openfoam.h"
#include "levelmorph/vec.h"

namespace lm::foam {

// A number as a dictionary writes it (10 significant digits), and a vector "(x y z)".
std::string num(double v);
std::string vec(const Vec3& v);
// A short figure for messages ("%.4g" by default).
std::string fmt(double v, const char* f = "%.4g");
// snappyHexMeshDict's meshQualityControls, shared by every case; `minVol` is the smallest cell volume
// accepted, m^3 (scale it with the case: a film-cooling hole's cells are ~1e-12 m^3). `relaxedExtra` adds
// entries to the `relaxed` sub-dictionary (used by layer addition from addLayersControls' nRelaxedIter on).
std::string snappyQualityControls(double minVol, const std::string& relaxedExtra = "");
// The FoamFile header of a dictionary or field file.
std::string header(const std::string& cls, const std::string& object, const std::string& location = "");
// A run stopped on convergence must leave the same solution whatever the load: the watcher sees the
// criterion hold up to a quarter of a second late and the solver runs on until it re-reads controlDict, so
// the iteration it stops at varies, and with it the fields a warm start maps and the case folder a user
// opens. Such a run therefore writes every `solutionWriteInterval(endTime)` iterations and keeps only the
// write at the last multiple of that interval at or before the iteration where the criterion first held
// (Pipeline::keepSolutionAt), which the solver has always passed when it is told to stop. The interval is
// the largest one from 20 down to 10 that divides endTime (OpenFOAM writes endTime only when it is a
// write time; the ceiling and its doubling then are), or endTime itself when none does: no intermediate
// writes, and the case keeps where the solver stopped, as before.
int solutionWriteInterval(int endTime);
// The controlDict lines that set a run's times and writes, shared by the drag and film-cooling cases.
// `purgeWrite` keeps the last 10 intermediate writes (the one kept is a few writes before the stop).
std::string controlDictTimes(const std::string& application, int endTime, int writeInterval);
// Case files are written to a temporary name and renamed (lm::Error naming the file on failure).
void writeText(const std::filesystem::path& path, const std::string& text);
void writeScript(const std::filesystem::path& path, const std::string& text);  // executable
// The whole file; empty when it cannot be read.
std::string readFile(const std::filesystem::path& p);
// True when `exe` is an executable on PATH.
bool onPath(const std::string& exe);
// The "FOAM FATAL ERROR" message of a log, on one line (or its last non-empty line).
std::string fatalMessage(const std::string& log);

// Throws lm::Error ("openfoam") naming the first of `programs` (plus decomposePar, reconstructPar and mpirun
// when np > 1) that is not on PATH, or a foamDir without etc/controlDict.
void requireTools(std::vector<std::string> programs, int np, const std::string& foamDir);

// The Allrun script of a case: the history it ends by printing (`historyGlob`), the meshing steps
// (`meshSteps`, one "run ..." line each), the steps between copying 0.orig and solving (`preSolve`), and
// the solver, serial or over the ranks of system/decomposeParDict.
std::string allrunScript(const std::string& title, const std::string& historyGlob,
                         const std::vector<std::string>& meshSteps, const std::vector<std::string>& preSolve,
                         const std::string& solver);
// The Allclean script: removes the mesh, results and logs (and `extra` files), keeps the set-up.
std::string allcleanScript(const std::string& extra);
// A case folder run before (it has a levelmorph_case.json) holds that run's mesh and results. A run in it
// again (a requeued Slurm job, a script's work_dir used twice) must not meet them: the solvers start from
// the latest time folder, and createPatch writes the new mesh into it. Removes what the Allclean script
// removes of them (the mesh, processor* and postProcessing, the logs, the time folders, 0 too: 0.orig is
// copied in again); in any other folder removes nothing.
void removePreviousRun(const std::filesystem::path& caseDir);

// Writes WORKDIR/evaluation.json (the evaluation as evaluation_json.h spells it); a failure to write is
// ignored (the evaluation itself is the result).
void writeEvaluationFile(const std::string& workDir, const Evaluation& ev);

// Runs one OpenFOAM program after another in the case folder, each logged to log.<name>, all within one
// time limit counted from `start`. A failing step fills ev.reason (timeout, divergence by SIGFPE, exit
// status with the fatal message) and returns false.
struct Pipeline {
  double timeoutSeconds;
  std::filesystem::path dir;
  std::chrono::steady_clock::time_point start;
  Evaluation& ev;
  std::vector<std::string> env;

  double remaining() const;
  bool step(const std::string& logName, const std::vector<std::string>& argv, ProcessResult* out = nullptr,
            const std::function<void()>& watch = {});
  // The solver, serial or as `mpirun -np N ... -parallel`.
  static std::vector<std::string> solverCommand(const std::string& solver, int np);
  // Runs checkMesh and records cells, max non-orthogonality and skewness; a failed check is a failure with
  // its "***" lines as the reason.
  bool checkMesh();
  // Copies 0.orig/* into 0/ (the fields a solve starts from).
  void copyInitialFields() const;
  // Tells a running solver to write its fields and stop: system/controlDict's `stopAt endTime;` becomes
  // `writeNow;` (OpenFOAM re-reads controlDict while it runs). False when the file has no such line or
  // cannot be written. Used by the stop-on-convergence watchers of the drag and film-cooling runs.
  bool requestWriteNow() const;
  // After a run: keeps the solution of time `keep` as the case's latest and only one (solutionWriteInterval
  // above): removes the other time folders above 0, in the case and in its processor folders, and in
  // postProcessing/*/ the folders of later times (surfaces and samples written there). False, removing
  // nothing, when `keep` was not written (the serial case's or processor0's folder is missing).
  bool keepSolutionAt(int keep) const;
  // After a round ending at `endTime`: keeps the last write at or before `convergedAt` (the iteration where
  // the objectives' criterion first held; 0 when it never did: the round's end) and records it as the
  // diagnostic solution_time. The one rule of both runners.
  void keepSolutionFor(size_t convergedAt, int endTime);
  // Warm start: maps the latest solution of the case folder `source` (only read) onto this case's mesh, into
  // 0/ (mapFields -consistent: both cases have the same patches; cells the source does not cover keep what
  // 0/ held; only the fields 0.orig has are kept). True when it did: ev.startedFrom names the solution. False when the
  // source has no solution or mapFields failed: ev gets a note ("started cold: ..."), its reason stays clear, and the
  // caller puts back its initial fields. Records the diagnostic seconds_map. `method`: mapFields' -mapMethod (empty:
  // its default, interpolate).
  bool mapSolutionFrom(const std::string& source, const std::string& method = "");
};

// The time a folder's name stands for (OpenFOAM's time folders are named by their time: 0, 302, 1e-05), or
// NaN when the name is not a number (0.orig, constant, processor0).
double folderTime(const std::string& name);
// The latest solution time of a case folder (a numeric folder above 0 holding U), or empty when none.
std::string latestSolution(const std::filesystem::path& caseDir);

}  // namespace lm::foam
