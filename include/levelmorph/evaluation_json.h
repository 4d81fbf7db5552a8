// The JSON codecs of the evaluation layer, in one place: an Evaluation (the evaluation.json of an OpenFOAM
// case, the result.json of `levelmorph evaluate` and of a Slurm job) and an EvaluatorSpec (the spec a
// Slurm job is given).
//
// Evaluation:   {"status": "done"|"failed", "objectives": {NAME: number}, "diagnostics": {NAME: number},
//                "reason": "...", "note": "...", "seconds": s, "work_dir": "...",
//                and from `levelmorph evaluate` also "evaluator": NAME and "shape": PATH}
//               "reason" and "note" are written when not empty. Non-finite numbers are written as null and
//               read back as absent (JSON has no NaN).
// EvaluatorSpec: {"kind": "openfoam", "case": "drag", "objectives": ["cd:min"], "timeout_seconds": 0,
//                 "geometric": {...}, "command": {...}, "openfoam": {...}}; every section is written, and a
//                 missing field or section reads as its default.
#pragma once
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "levelmorph/evaluate.h"
#include "levelmorph/evaluator_spec.h"

namespace lm {

/// @brief An evaluation as a JSON object.
/// @param evaluatorName, shape  written as "evaluator" and "shape" when not empty (`levelmorph evaluate`).
nlohmann::json evaluationToJsonValue(const Evaluation& e, const std::string& evaluatorName = "",
                                     const std::string& shape = "");

/// @brief evaluationToJsonValue() as text (two-space indent, trailing newline).
std::string evaluationToJson(const Evaluation& e, const std::string& evaluatorName = "", const std::string& shape = "");

/// @brief Reads an evaluation; every writer's files so far read (extra fields such as "evaluator" are
///        ignored, a missing field is its default, a failed one without a reason gets "failed (no reason
///        given)").
/// @param source  the file or job the text came from, for errors.
/// @throw lm::Error (source `source`) for text that is not a JSON object with "status", or a field of the
///        wrong type (the message names the field).
Evaluation evaluationFromJsonValue(const nlohmann::json& j, const std::string& source);
Evaluation evaluationFromJson(const std::string& text, const std::string& source);

/// @brief An evaluator spec as a JSON object, every field of every section included.
nlohmann::json evaluatorSpecToJsonValue(const EvaluatorSpec& spec);

/// @brief evaluatorSpecToJsonValue() as text (two-space indent, trailing newline).
std::string evaluatorSpecToJson(const EvaluatorSpec& spec);

/// @brief Reads an evaluator spec. Checks the JSON, not the values (makeEvaluator() does that).
/// @param source  the file or option the text came from, for errors.
/// @throw lm::Error naming the field by its JSON path ("openfoam.re", "kind", "objectives") for an unknown
///        field, a field of the wrong type, an unknown kind, or an objective that parseObjective() refuses;
///        source `source` for text that is not a JSON object.
EvaluatorSpec evaluatorSpecFromJsonValue(const nlohmann::json& j, const std::string& source);
EvaluatorSpec evaluatorSpecFromJson(const std::string& text, const std::string& source);

}  // namespace lm
