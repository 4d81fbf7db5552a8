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
#include "levelmorph/mesh_io.h"
#include "levelmorph/morph_run.h"
#include "morph_folder.h"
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
  out.dir =
      test::morphFolder(test::tempDir("frame_eval") + "/m", Solid::sphere(0.5), Solid::box({0.8, 0.8, 0.8}), 6, 20);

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
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "index,frame,status,volume,seconds,cells,iterations,reason,started_from");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_NE(csv.find("\n5,frames/frame_005.stl,done,"), std::string::npos) << csv;
}

// Records the hints it is given (into `hints`, which outlives it: evaluateMorphFolder owns the evaluator);
// fails the shape named `failing`.
class HintRecorder : public Evaluator {
 public:
  HintRecorder(std::vector<std::string>* hints, std::string failing) : hints(hints), failing(std::move(failing)) {}
  std::string name() const override { return "test:hints"; }
  std::vector<std::string> objectiveNames() const override { return {"one"}; }
  Evaluation evaluate(const std::string& stl, const std::string& workDir, uint64_t seed) override {
    return evaluateFrom(stl, workDir, seed, {});
  }
  Evaluation evaluateFrom(const std::string& stl, const std::string& workDir, uint64_t,
                          const StartHint& start) override {
    hints->push_back(start.caseDir);
    Evaluation e;
    e.workDir = workDir;
    e.startedFrom = start.caseDir;
    if (fs::path(stl).filename() == failing) {
      e.reason = "failed (test)";
      return e;
    }
    e.status = Evaluation::Status::Done;
    e.objectives["one"] = 1;
    return e;
  }
  bool takesStartHints() const override { return true; }
  std::vector<std::string>* hints;
  std::string failing;
};

// Issue 15: each frame of a morph folder starts from the nearest earlier frame that was evaluated
// successfully (frame 0 from nothing); recorded in evaluation.json and .csv.
TEST(FrameEvaluation, EachFrameStartsFromTheNearestEarlierDoneFrame) {
  MorphOutput out;
  out.dir = test::morphFolder(test::tempDir("frame_eval_warm") + "/m", Solid::sphere(0.5), Solid::box({0.8, 0.8, 0.8}),
                              4, 16);
  std::vector<std::string> hints;
  const EvaluatorSpec spec = volumeSpec();
  const MorphFolderEvaluation res =
      evaluateMorphFolder(out.dir, std::make_unique<HintRecorder>(&hints, "frame_001.stl"), spec, {});
  const std::string w = out.dir + "/eval/";
  ASSERT_EQ(hints.size(), 4u);
  EXPECT_EQ(hints[0], "");
  EXPECT_EQ(hints[1], w + "frame_000");
  EXPECT_EQ(hints[2], w + "frame_000");  // frame 1 failed: the nearest done frame is 0
  EXPECT_EQ(hints[3], w + "frame_002");
  EXPECT_EQ(res.frames[3].evaluation.startedFrom, w + "frame_002");
  const nlohmann::json j = nlohmann::json::parse(readText(res.summary));
  EXPECT_EQ(j["frames"][3]["started_from"], w + "frame_002");
  EXPECT_FALSE(j["frames"][0].contains("started_from"));
  const std::string csv = readText(out.dir + "/evaluation.csv");
  EXPECT_NE(csv.find("," + w + "frame_002\n"), std::string::npos) << csv;
  // The hinted folders are read, never emptied: frame 0's result is still there.
  EXPECT_TRUE(fs::exists(w + "frame_000/result.json"));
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

// `levelmorph evaluate STL -o DIR` empties DIR first: only when it is absent, empty or an evaluation's own
// folder (its marker, or what an evaluation writes). A folder of the user's is refused and left untouched.
TEST(FrameEvaluation, EmptiesOnlyEvaluationFolders) {
  const std::string root = test::tempDir("fresh_folder");
  const std::string stl = root + "/box.stl";
  writeStl(stl, test::boxMesh({0, 0, 0}, {1, 1, 1}));
  auto ev = makeEvaluator(volumeSpec());

  const std::string user = root + "/user";
  fs::create_directories(user);
  std::ofstream(user + "/thesis.tex") << "precious";
  try {
    evaluateInFreshFolder(*ev, stl, user, 0);
    FAIL() << "a folder that is not an evaluation's was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.source(), user);
    EXPECT_NE(std::string(e.what()).find("not a levelmorph evaluation folder"), std::string::npos) << e.what();
  }
  EXPECT_EQ(readText(user + "/thesis.tex"), "precious");
  EXPECT_FALSE(fs::exists(user + "/result.json"));

  // An evaluation's folder is emptied and used again, with or without the marker (folders from before it).
  const std::string mine = root + "/mine";
  ASSERT_TRUE(evaluateInFreshFolder(*ev, stl, mine, 0).ok());
  EXPECT_TRUE(fs::exists(mine + "/.levelmorph-evaluation"));
  std::ofstream(mine + "/stale.txt") << "from the last run";
  ASSERT_TRUE(evaluateInFreshFolder(*ev, stl, mine, 0).ok());
  EXPECT_FALSE(fs::exists(mine + "/stale.txt"));
  fs::remove(mine + "/.levelmorph-evaluation");
  ASSERT_TRUE(evaluateInFreshFolder(*ev, stl, mine, 0).ok());  // known by its result.json
  EXPECT_TRUE(fs::exists(mine + "/result.json"));

  // A file where the folder should be is refused too.
  std::ofstream(root + "/file") << "x";
  EXPECT_THROW(evaluateInFreshFolder(*ev, stl, root + "/file", 0), Error);
  EXPECT_EQ(readText(root + "/file"), "x");
}

}  // namespace
}  // namespace lm
