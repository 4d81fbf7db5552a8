// Evaluating a shape file, and every frame of a morph folder (morph_run.h): what `levelmorph evaluate`
// runs.
//
//   DIR/frames/frame_NNN.stl     the frames, in name order; every `every`-th one and the last are evaluated
//   WORK/frame_NNN/              one fresh work folder per frame (WORK defaults to DIR/eval), with result.json
//   WORK/sizing/                 the domain sizing's cases (drag, with sizeDomain)
//   DIR/evaluation.json, .csv    every evaluated frame: status, objectives, seconds, cells, iterations,
//                                reason, started_from; rewritten after each frame, so a long run can be
//                                watched and an interrupted one keeps what it has
//
// Warm starts along the morph: each frame is given the work folder of the nearest earlier frame that was
// evaluated successfully as a StartHint (evaluate.h). Frames run one after another, so the hint never
// depends on timing; an evaluator that cannot use a hint (or has warm starts off: OpenFoamOptions::
// warmStart) starts cold. The hinted folder is only read.
#pragma once
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "levelmorph/evaluate.h"
#include "levelmorph/evaluator_spec.h"
#include "levelmorph/openfoam.h"

namespace lm {

struct FrameEvaluationOptions {
  int every = 1;            // evaluate every N-th frame (and the last); at least 1
  std::string workDir;      // empty: DIR/eval
  bool sizeDomain = false;  // OpenFOAM drag: first widen the domain on the first and last frames until the
                            // wake does not reach the side walls (the paper's procedure; sizeDomain())
};

struct FrameEvaluation {
  size_t index = 0;  // position of the frame among the folder's frames
  std::string stl;   // the frame, relative to the folder: "frames/frame_007.stl"
  Evaluation evaluation;
};

// What a front end reports while the frames are evaluated; each is optional.
struct FrameEvaluationEvents {
  std::function<void(const std::string& firstStl, const std::string& lastStl)> sizing;  // sizing starts
  std::function<void(const DomainSizing&)> sized;
  // One frame done; `ev` is the evaluator it ran with (the sized domain's, after sizing).
  std::function<void(const Evaluator& ev, const FrameEvaluation&)> frame;
};

struct MorphFolderEvaluation {
  std::vector<FrameEvaluation> frames;  // in frame order
  std::string workDir;                  // where the work folders are
  std::string summary;                  // DIR/evaluation.json (evaluation.csv beside it)
  int succeeded() const;
};

// @brief Evaluates the STL `stl` in the work folder `workDir`, emptied (or created) first, and writes the
// evaluation there as result.json. What `levelmorph evaluate` does for one shape and for each frame. Only
// an absent or empty folder or an evaluation's own (its `.levelmorph-evaluation` marker, or from before the
// marker its levelmorph_case.json, evaluation.json or an evaluation's result.json) is emptied; any other
// is refused, untouched.
// @param start  a nearby solution to start from (Evaluator::evaluateFrom); empty: evaluate() as before
// @throw lm::Error(workDir, ...) when the folder cannot be made, is not an evaluation's, or is the hinted
// folder itself; a failed evaluation is returned.
Evaluation evaluateInFreshFolder(Evaluator& ev, const std::string& stl, const std::string& workDir, uint64_t seed,
                                 const StartHint& start = {});

// Builds an evaluator from its spec; makeEvaluator by default. A front end passes one that names its own
// flags in errors.
using EvaluatorFactory = std::function<std::unique_ptr<Evaluator>(const EvaluatorSpec&)>;

// @brief Evaluates the frames of the morph folder `dir` (seed: the frame's index), writing the files above.
// @param ev    the evaluator `spec` describes, built by the caller (which has reported its errors already)
// @param make  rebuilds it from `spec` with the sized domain (sizeDomain only)
// @throw lm::Error(dir, ...) when `dir` has no frames/ or no .stl frames, or sizing is asked of another
// evaluator than the drag case's; what `make` and the domain sizing throw. A failed evaluation is recorded
// in the result and the files, never thrown.
MorphFolderEvaluation evaluateMorphFolder(const std::string& dir, std::unique_ptr<Evaluator> ev,
                                          const EvaluatorSpec& spec, const FrameEvaluationOptions& opt,
                                          const FrameEvaluationEvents& events = {},
                                          const EvaluatorFactory& make = makeEvaluator);

}  // namespace lm
