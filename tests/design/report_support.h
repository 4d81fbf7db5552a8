// A small finished two-objective run for the report tests (one GA phase and one exploration).
#pragma once
#include <string>

#include "design_support.h"
#include "test_support.h"

namespace lm::test {

inline std::string reportRun(const std::string& tag) {
  const std::string dir = tempDir(tag);
  OptimizeOptions o;
  o.runDir = dir;
  for (const char* s : {"cylinder:r=0.5,h=1", "cone:r=0.5,h=1", "box:size=1"})
    o.parents.push_back({s, parseSolidSpec(s)});
  o.objectives = {{"symdiff", false}, {"volume", true}};
  o.morph.frames = 5;
  o.morph.lattice.resolution = 24;
  o.maxGenerations = 2;
  o.exploreRounds = 1;
  SymDiffEvaluator ev(Solid::sphere(0.5), BBox{{-0.7, -0.7, -0.7}, {0.7, 0.7, 0.7}}, 28);
  std::shared_ptr<Evaluator> shared(&ev, [](Evaluator*) {});
  auto ex = makeLocalExecutor(shared, 2);
  optimize(o, ev, *ex);
  return dir;
}

}  // namespace lm::test
