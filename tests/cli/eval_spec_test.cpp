// The evaluator spec at the command line: a Slurm job's `optimize --eval-spec SPEC --eval-one ...` (spec as
// JSON text or a file), and evaluator errors reported with the subcommand's flags.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "levelmorph/evaluation_json.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/store.h"
#include "test_support.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class EvalSpecCli : public ::testing::Test {
 protected:
  std::string dir = test::tempDir("cli_eval_spec");
  std::string box = dir + "/b.stl";
  void SetUp() override { writeStl(box, test::boxMesh({0, 0, 0}, {2, 1, 1})); }
};

TEST_F(EvalSpecCli, EvalOneReadsTheSpecAsTextOrFile) {
  const std::string spec = R"({"kind": "geometric", "objectives": ["volume:min", "area:max"]})";
  std::string out;
  ASSERT_EQ(test::runCli("optimize --eval-spec '" + spec + "' --eval-one " + box + " " + dir + "/w1 5", &out), 0)
      << out;
  const Evaluation a = evaluationFromJson(slurp(dir + "/w1/result.json"), "result.json");
  ASSERT_TRUE(a.ok()) << a.reason;
  EXPECT_NEAR(a.objectives.at("volume"), 2, 1e-12);
  EXPECT_NEAR(a.objectives.at("area"), 10, 1e-12);

  std::ofstream(dir + "/spec.json") << spec;
  ASSERT_EQ(test::runCli("optimize --eval-spec " + dir + "/spec.json --eval-one " + box + " " + dir + "/w2 5", &out), 0)
      << out;
  const Evaluation b = evaluationFromJson(slurp(dir + "/w2/result.json"), "result.json");
  EXPECT_EQ(b.objectives, a.objectives);
}

// Issue 15: a Slurm job's warm start. The job script exports the finished case as LM_START_FROM;
// `--eval-one` reads it (as --start-from) and hands it to the evaluator, here a command that reports the
// folder it was given as its results.json's started_from.
TEST_F(EvalSpecCli, EvalOneStartsFromTheCaseInLmStartFrom) {
  std::ofstream(dir + "/cmd_spec.json")
      << R"({"kind": "command", "command": {"command": )"
      << R"("printf '{\"v\": 1, \"started_from\": \"%s\"}' \"$LM_START_FROM\" > results.json"}})";
  const std::string spec = dir + "/cmd_spec.json";
  fs::create_directories(dir + "/earlier");
  std::string out;
  ASSERT_EQ(test::runCli("optimize --eval-spec " + spec + " --eval-one " + box + " " + dir + "/w3 5 --start-from " +
                             dir + "/earlier",
                         &out),
            0)
      << out;
  const Evaluation a = evaluationFromJson(slurp(dir + "/w3/result.json"), "result.json");
  ASSERT_TRUE(a.ok()) << a.reason;
  EXPECT_EQ(a.startedFrom, fs::absolute(dir + "/earlier").string());
  ASSERT_EQ(test::runCli("optimize --eval-spec " + spec + " --eval-one " + box + " " + dir + "/w4 5", &out), 0) << out;
  EXPECT_EQ(evaluationFromJson(slurp(dir + "/w4/result.json"), "result.json").startedFrom, "");  // cold
}

TEST_F(EvalSpecCli, BadSpecNamesTheField) {
  std::string out;
  EXPECT_EQ(test::runCli("optimize --eval-spec '{\"kind\": \"geometric\", \"geometric\": {\"resolutoin\": 3}}' "
                         "--eval-one " +
                             box + " " + dir + "/w 1",
                         &out),
            1);
  EXPECT_NE(out.find("geometric.resolutoin"), std::string::npos) << out;
  EXPECT_EQ(test::runCli("optimize --eval-spec '{\"kind\": \"tunnel\"}' --eval-one " + box + " " + dir + "/w 1", &out),
            1);
  EXPECT_NE(out.find("kind"), std::string::npos) << out;
}

void writeScript(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  fs::permissions(path, fs::perms::owner_all);
}

// `optimize --executor slurm` against a fake Slurm on PATH (sbatch runs the job script at once): every
// job builds the run's evaluator from RUN/evaluator_spec.json, and the run gives what a local run gives.
TEST_F(EvalSpecCli, SlurmJobsBuildTheEvaluatorFromTheSpecFile) {
  const std::string bin = dir + "/bin";
  fs::create_directories(bin);
  writeScript(bin + "/sbatch",
              "#!/bin/sh\n"
              "script=$(printf '%s' \"$2\" | tr -d \"'\")\n"  // sbatch --parsable 'SCRIPT'
              "n=$(cat \"$0.count\" 2>/dev/null || echo 100); echo $((n + 1)) > \"$0.count\"\n"
              "(cd \"$(dirname \"$script\")\" && bash \"$script\" > slurm.log 2>&1)\n"
              "echo $n\n");
  writeScript(bin + "/squeue", "#!/bin/sh\nexit 0\n");  // finished jobs are gone from the queue
  writeScript(bin + "/sacct",
              "#!/bin/sh\nfor a; do ids=$a; done\necho \"$ids\" | tr ',' '\\n' | sed 's/$/|COMPLETED|0:0/'\n");
  const std::string args =
      " optimize cylinder:r=0.5,h=1 cone:r=0.5,h=1 box:size=1 --objective volume:max --res 20 --frames 4"
      " --max-generations 1 --explore 0 -q --no-report -o ";
  const std::string cmd = "PATH=" + bin + ":$PATH " + std::string(LM_CLI) + args + dir + "/slurm --executor slurm" +
                          " --slurm-poll 0.05 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  ASSERT_EQ(pclose(p), 0) << out;

  const EvaluatorSpec spec = evaluatorSpecFromJson(slurp(dir + "/slurm/evaluator_spec.json"), "evaluator_spec.json");
  EXPECT_EQ(spec.kind, "geometric");
  EXPECT_EQ(spec.objectives, (std::vector<ObjectiveSpec>{{"volume", true}}));
  std::string local;
  ASSERT_EQ(test::runCli(args + dir + "/local", &local), 0) << local;
  EvalStore a(dir + "/slurm/store.sqlite"), b(dir + "/local/store.sqlite");
  const auto sa = a.shapes(), sb = b.shapes();
  ASSERT_EQ(sa.size(), sb.size());
  ASSERT_FALSE(sa.empty());
  for (size_t i = 0; i < sa.size(); ++i) {
    EXPECT_EQ(sa[i].objectives, sb[i].objectives) << i;
    EXPECT_NE(sa[i].jobId, "") << "not run as a job";
  }
  EXPECT_NE(slurp(dir + "/slurm/evals/" + std::to_string(sa[0].id) + "/job.sh").find(" --eval-spec "),
            std::string::npos);
}

// The library names fields ("objectives", "command", "resolution"); the CLI prints its own flags.
TEST_F(EvalSpecCli, EvaluatorErrorsNameTheFlags) {
  std::string out;
  EXPECT_EQ(test::runCli("evaluate " + box + " --solver geometric --objective weight", &out), 1);
  EXPECT_EQ(out.rfind("levelmorph: --objective: ", 0), 0u) << out;
  EXPECT_EQ(test::runCli("evaluate " + box + " --solver command", &out), 1);
  EXPECT_EQ(out.rfind("levelmorph: --command: ", 0), 0u) << out;
  EXPECT_EQ(test::runCli("evaluate " + box + " --solver geometric --objective mean_distance", &out), 1);
  EXPECT_EQ(out.rfind("levelmorph: --reference: ", 0), 0u) << out;
  EXPECT_EQ(
      test::runCli("optimize --solver geometric --objective volume:up --eval-one " + box + " " + dir + "/w 1", &out),
      1);
  EXPECT_EQ(out.rfind("levelmorph: --objective: ", 0), 0u) << out;
  EXPECT_EQ(test::runCli("optimize --solver geometric --objective weight --eval-one " + box + " " + dir + "/w 1", &out),
            1);
  EXPECT_EQ(out.rfind("levelmorph: --objective: ", 0), 0u) << out;
  // Averaging over placements of the flow mesh is the drag case's; out of range is refused by the flag.
  EXPECT_EQ(test::runCli("evaluate " + box + " --solver openfoam --case film-cooling --placements 2", &out), 1);
  EXPECT_EQ(out.rfind("levelmorph: --placements: belongs to the drag case", 0), 0u) << out;
  EXPECT_NE(test::runCli("evaluate " + box + " --solver openfoam --placements 0", &out), 0);
  EXPECT_NE(out.find("--placements"), std::string::npos) << out;
}

// `--mesh PRESET` gives the preset's every field, then the mesh flags given over it. (The coarse preset's
// strict layer check, a field without a flag, reached optimize only once the CLI stopped copying the
// preset field by field; since 2026-12-25 every preset has the relaxed one.) The run's evaluator_spec.json is what its
// evaluations and Slurm jobs use; the 1 s timeout fails the solves, which this test does not need.
TEST_F(EvalSpecCli, MeshPresetThenTheGivenMeshFlags) {
  const std::string a = dir + "/a.stl", c = dir + "/c.stl";
  writeStl(a, test::boxMesh({0, 0, 0}, {1, 1, 1}));
  writeStl(c, test::boxMesh({0, 0, 0}, {1, 2, 1}));
  std::string out;
  ASSERT_EQ(
      test::runCli("optimize " + a + " " + box + " " + c + " -o " + dir + "/run --solver openfoam --mesh coarse " +
                       "--layers 3 --timeout 1 --frames 3 --max-generations 1 -q",
                   &out),
      0)
      << out;
  const OpenFoamOptions o =
      evaluatorSpecFromJson(slurp(dir + "/run/evaluator_spec.json"), "evaluator_spec.json").openfoam;
  EXPECT_EQ(o.layers, 3);        // the flag
  EXPECT_EQ(o.surfaceLevel, 2);  // the preset's
  EXPECT_EQ(o.wakeLevel, 1);
  EXPECT_TRUE(o.relaxedLayerQuality);  // the preset's, no flag
}

}  // namespace
}  // namespace lm
