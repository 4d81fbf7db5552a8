// Discretisation uncertainty of a design run (issue 15, deliverable 4): the run's parents and its best shape
// evaluated on three mesh levels, and the grid convergence index (grid_convergence.h) of the run's first
// objective for each, so a user can see whether the best shape's advantage is larger than the mesh error.
// The levels are evaluator specs: the drag case's mesh presets (coarse, default, fine) or the film-cooling
// case's (coarse, medium, fine), applied to the run's own settings.
//
//   RUN/gci/<shape id>/<level>/   one case per shape and level (result.json inside; a level whose
//                                 result.json holds a done evaluation by the same evaluator is reused)
//   RUN/gci.json                  the study: levels, per shape the values, cells and the GCI figures
//
// The report (report.h) adds a section when RUN/gci.json exists. Each level starts cold: a level is a
// different mesh of the same shape, and the GCI must not carry another level's solution.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "levelmorph/evaluate.h"
#include "levelmorph/evaluator_spec.h"
#include "levelmorph/frame_evaluation.h"  // EvaluatorFactory
#include "levelmorph/grid_convergence.h"

namespace lm {

struct GridStudyLevel {
  std::string name;    // "coarse", "default", "fine" (the mesh presets), or any label
  EvaluatorSpec spec;  // the whole evaluator at this level
};

struct GridStudyShape {
  std::string label;  // "parent A", "best"
  int64_t shapeId = 0;
  std::string stl;
  std::vector<Evaluation> levels;  // coarse to fine, as the study's levels
  std::vector<double> values;      // the objective at each level (NaN: failed)
  std::vector<double> cells;       // cells at each level
  GridConvergence gci;             // phi1 = the finest level
  double r21 = 0, r32 = 0;         // from the cell counts, (N_fine / N_coarse)^(1/3)
};

struct GridStudy {
  std::string objective;  // the run's objective 1: "cd", "eta"
  std::vector<std::string> levels;
  std::vector<GridStudyShape> shapes;
  std::string path;  // RUN/gci.json
};

// @brief The mesh levels from the presets `names` (coarse to fine) applied to `base` (the run's own
//        settings): the drag case's (applyMeshPreset) or the film-cooling case's (applyFilmCoolingPreset).
// @throw lm::Error ("mesh") for a preset the case does not know, naming those it does; ("kind") for an
//        evaluator without mesh presets (only the OpenFOAM cases have them).
std::vector<GridStudyLevel> presetLevels(const EvaluatorSpec& base, const std::vector<std::string>& names);

// @brief The three presets a study of `spec`'s case takes unless told otherwise, coarse to fine: drag
//        coarse, default, fine; film cooling coarse, medium, fine (each one step finer everywhere).
// @throw lm::Error ("kind") for an evaluator without mesh presets.
std::vector<std::string> defaultGridLevels(const EvaluatorSpec& spec);

// @brief Runs the study on the run in `runDir`: its root parents (their first frames) and its best shape by
//        objective 1, each at every level (exactly three, coarse to fine), and writes RUN/gci.json. Each
//        level's evaluation must report its "cells" (the refinement ratios come from them).
// @param shapeDone  called after each shape (optional)
// @param make       builds each level's evaluator from its spec (makeEvaluator by default)
// @throw lm::Error when RUN holds no run, the levels are not three, a level's evaluator cannot be built, or
//        it does not return the run's objective 1.
GridStudy runGridStudy(const std::string& runDir, const std::vector<GridStudyLevel>& levels,
                       const std::function<void(const GridStudyShape&)>& shapeDone = {},
                       const EvaluatorFactory& make = makeEvaluator);

// RUN/gci.json read back; nullopt when the run has none.
std::optional<GridStudy> readGridStudy(const std::string& runDir);

}  // namespace lm
