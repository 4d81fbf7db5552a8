// Evaluating every frame of a morph folder (include/levelmorph/frame_evaluation.h), with the geometric
// evaluator: which frames, the work folders, and evaluation.json / .csv.
#include "levelmorph/frame_evaluation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "levelmorph/error.h"
#include "levelmorph/morph_run.h"
#include "test_support.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

std::string readText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

EvaluatorSpec volumeSpec() {
  EvaluatorSpec spec;
  spec.kind = "geometric";
  spec.objectives = {{"volume", false}};
  return spec;
}

TEST(FrameEvaluation, EveryNthFrameAndTheLast) {
  MorphOutput out;
  out.dir = test::tempDir("frame_eval") + "/m";
  out.vtp = false;
  MorphOptions mo;
  mo.frames = 6;
  mo.lattice.resolution = 20;
  morphToFolder(Solid::sphere(0.5), Solid::box({0.8, 0.8, 0.8}), mo, out);

  FrameEvaluationOptions opt;
  opt.every = 2;
  std::vector<size_t> seen;
  FrameEvaluationEvents events;
  events.frame = [&](const Evaluator& ev, const FrameEvaluation& f) {
    EXPECT_EQ(ev.objectiveNames(), std::vector<std::string>{"volume"});
    seen.push_back(f.index);
  };
  const EvaluatorSpec spec = volumeSpec();
  const MorphFolderEvaluation r = evaluateMorphFolder(out.dir, makeEvaluator(spec), spec, opt, events);
  EXPECT_EQ(seen, (std::vector<size_t>{0, 2, 4, 5}));
  ASSERT_EQ(r.frames.size(), 4u);
  EXPECT_EQ(r.succeeded(), 4);
  EXPECT_EQ(r.frames[1].stl, "frames/frame_002.stl");
  EXPECT_EQ(r.workDir, out.dir + "/eval");
  for (const auto& f : r.frames) EXPECT_TRUE(fs::exists(fs::path(r.workDir) / fs::path(f.stl).stem() / "result.json"));

  const nlohmann::json j = nlohmann::json::parse(readText(r.summary));
  EXPECT_EQ(j["frames"].size(), 4u);
  EXPECT_EQ(j["frames"][3]["index"], 5);
  const std::string csv = readText(out.dir + "/evaluation.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "index,frame,status,volume,seconds,cells,iterations,reason");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_NE(csv.find("\n5,frames/frame_005.stl,done,"), std::string::npos) << csv;
}

TEST(FrameEvaluation, RefusesAFolderWithoutFrames) {
  const std::string dir = test::tempDir("frame_eval_empty");
  const EvaluatorSpec spec = volumeSpec();
  try {
    evaluateMorphFolder(dir, makeEvaluator(spec), spec, {});
    FAIL() << "no frames/, no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.source(), dir);
  }
}

}  // namespace
}  // namespace lm
