// Which evaluator to build, as one value: the kind, the OpenFOAM case, the objectives and every setting.
//
// Every front end (`levelmorph evaluate`, `levelmorph optimize` and its Slurm `--eval-one` jobs, Lua,
// Python) fills an EvaluatorSpec and calls makeEvaluator(); a Slurm job gets the spec as JSON
// (include/levelmorph/evaluation_json.h), not as re-spelled flags. Errors name the spec's fields as the
// JSON spells them ("iterations", "re", "objectives"); a front end maps them to its own spelling.
//
// Adding an evaluator: its options struct as a member here, its section in the JSON codec
// (src/flow/evaluation_json.cpp), one entry in the factory's table (src/flow/evaluator_spec.cpp), and the
// front ends' flags or options.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "levelmorph/evaluate.h"
#include "levelmorph/film_cooling.h"
#include "levelmorph/objectives.h"
#include "levelmorph/openfoam.h"

namespace lm {

// One objective and its direction, written NAME[:min|max] (default min).
struct ObjectiveSpec {
  std::string name;  // one of the evaluator's objectiveNames()
  bool maximize = false;
  bool operator==(const ObjectiveSpec&) const = default;
};

/// @brief Parses one objective, "NAME", "NAME:min" or "NAME:max".
/// @details The direction is taken after the last ':', so a name may itself contain ':' when a direction
///          follows ("a:b:max").
/// @throw lm::Error (source "objectives") for an empty name or a direction other than min or max; the
///        message says "NAME:min or NAME:max".
ObjectiveSpec parseObjective(const std::string& text);

/// @brief Parses a comma list of objectives, "volume:max,area".
/// @throw lm::Error (source "objectives") as parseObjective(), also for an empty entry.
std::vector<ObjectiveSpec> parseObjectiveList(const std::string& text);

/// @brief The text parseObjective() reads back: "NAME:min" or "NAME:max".
std::string formatObjective(const ObjectiveSpec& o);

struct EvaluatorSpec {
  std::string kind = "geometric";  // "geometric", "openfoam" or "command" (evaluatorKinds())
  std::string flowCase = "drag";   // kind "openfoam": which case (openFoamCases()); unused by other kinds
  // Non-empty: the objectives the evaluator returns, replacing the kind's own list (geometric.objectives,
  // command.objectives). Empty: the kind's own list (geometric: volume; command: whatever the command
  // reports; openfoam drag: cd). The directions are for the optimiser; evaluators ignore them.
  std::vector<ObjectiveSpec> objectives;
  GeometricOptions geometric;
  CommandOptions command;
  OpenFoamOptions openfoam;
  FilmCoolingOptions filmCooling;  // kind "openfoam", case "film-cooling"
  // > 0: seconds per evaluation, replacing the kind's own limit (command.timeoutSeconds,
  // openfoam.timeoutSeconds). 0: the kind's own.
  double timeoutSeconds = 0;

  // The objective names, in order (the spec's own, or empty when it relies on the kind's list).
  std::vector<std::string> objectiveNames() const;
};

/// @brief The kinds makeEvaluator() knows: "geometric", "openfoam", "command".
std::vector<std::string> evaluatorKinds();

/// @brief The cases of kind "openfoam": "drag", "film-cooling".
std::vector<std::string> openFoamCases();

/// @brief Checks that makeEvaluator() knows the spec's kind and, for kind "openfoam", its case.
/// @throw lm::Error with source "kind" or "case", listing the known ones.
void checkEvaluatorKind(const EvaluatorSpec& spec);

/// @brief Builds the evaluator `spec` describes.
/// @param spec  the kind, case, objectives and settings; only the kind's own settings are read.
/// @return a ready evaluator; for kind "openfoam" the OpenFOAM installation has been checked.
/// @throw lm::Error naming the field at fault: "kind" or "case" (unknown; the message lists the known
///        ones), "objectives" (unknown geometric objective, an objective the case does not return),
///        "reference", "resolution", "command", "timeout_seconds", the OpenFOAM settings ("re",
///        "iterations", "np", "background_cells", ...); "openfoam" when OpenFOAM is not installed.
std::unique_ptr<Evaluator> makeEvaluator(const EvaluatorSpec& spec);

/// @brief The evaluators' measured repeatabilities (Evaluator::repeatability, the GA's default tie
/// tolerance) as one phrase for help texts and references, from the constants themselves: "for drag's cd
/// 5.7 % on the default mesh, ...; 0 for exact objectives".
std::string measuredRepeatabilities();

}  // namespace lm
