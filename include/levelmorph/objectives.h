// Objectives besides the OpenFOAM drag: geometric measures of the shape, and a user's own command.
// Both are lm::Evaluator, so the optimiser and `levelmorph evaluate` treat every back end alike.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "levelmorph/evaluate.h"
#include "levelmorph/openfoam.h"

namespace lm {

/// @brief Settings of GeometricEvaluator. Geometric objectives of the frame STL:
///   volume, area               of the closed surface (lm::analyse)
///   compactness                volume / area (world units; a sphere of radius r gives r/3)
///   sphericity                 pi^(1/3) (6V)^(2/3) / A (1 for a sphere)
///   symmetric_difference       |shape xor reference| volume, both rasterised on one lattice (needs a reference)
///   mean_distance              mean |distance| between the surfaces, both ways, area weighted (needs a reference)
struct GeometricOptions {
  std::vector<std::string> objectives = {"volume"};
  std::string reference;  // reference STL/OBJ for the distance objectives
  int resolution = 128;   // lattice for symmetric_difference: voxels across the union of both boxes
};

/// @brief Evaluates the geometric objectives of GeometricOptions. A shape that cannot be read or measured
/// is a Failed evaluation with its reason.
class GeometricEvaluator : public Evaluator {
 public:
  /// @throw lm::Error when no objective is given or one is unknown, a distance objective has no
  /// reference, the reference cannot be read (as readMesh() throws), or resolution < 8
  explicit GeometricEvaluator(GeometricOptions opt);  // throws lm::Error on an unknown objective / bad reference
  /// @brief "geometric:" with the objectives, and ":ref=" with the reference's file name when there is one.
  std::string name() const override;
  std::vector<std::string> objectiveNames() const override { return opt_.objectives; }
  Evaluation evaluate(const std::string& stlPath, const std::string& workDir, uint64_t seed) override;
  /// @brief The objective names GeometricOptions::objectives may hold.
  static std::vector<std::string> known();

 private:
  GeometricOptions opt_;
  TriMesh reference_;
};

/// @brief Settings of CommandEvaluator: a user's command, run by /bin/sh -c in the work folder with the
/// shape's absolute path as $1 and in the
/// environment as LM_SHAPE (also LM_WORKDIR and LM_SEED): e.g. `./solver.sh "$1"` or `python3 eval.py`
/// reading LM_SHAPE (and, for a warm start, LM_START_FROM: a nearby shape's folder). Results are read back from
/// `results.json` in the work folder ({"cd": 0.4, ...} or {"objectives": {...}}) if the command wrote one, else from
/// stdout lines "name=value". A non-zero exit, a timeout (the process group is killed) or a missing objective is a
/// failed evaluation; the reason carries the tail of stderr.
struct CommandOptions {
  std::string command;                  // e.g. "./my_solver.sh" or "python3 eval.py"
  std::vector<std::string> objectives;  // names expected; empty: whatever the command reports
  double timeoutSeconds = 3600;
};

/// @brief Evaluates a shape by running the user's command of CommandOptions.
class CommandEvaluator : public Evaluator {
 public:
  /// @throw lm::Error ("command") when the command is empty
  explicit CommandEvaluator(CommandOptions opt);
  std::string name() const override { return "command:" + opt_.command; }
  std::vector<std::string> objectiveNames() const override { return opt_.objectives; }
  Evaluation evaluate(const std::string& stlPath, const std::string& workDir, uint64_t seed) override;
  /// @brief As evaluate(), with LM_START_FROM set to the hint's folder (absolute); the evaluation's
  /// startedFrom is what the command's results.json says under "started_from" (a string), if anything.
  Evaluation evaluateFrom(const std::string& stlPath, const std::string& workDir, uint64_t seed,
                          const StartHint& start) override;

 private:
  Evaluation run(const std::string& stlPath, const std::string& workDir, uint64_t seed, const std::string& startFrom);
  CommandOptions opt_;
};

/// @brief Reads "name=value" lines (other lines ignored; the last value of a name wins).
/// @param text  the command's stdout
/// @return the values by name
std::map<std::string, double> parseNameValueLines(const std::string& text);

}  // namespace lm
