// The evaluator spec at the command line: a Slurm job's `optimize --eval-spec SPEC --eval-one ...` (spec as
// JSON text or a file), and evaluator errors reported with the subcommand's flags.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "levelmorph/evaluation_json.h"
#include "levelmorph/mesh_io.h"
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
}

}  // namespace
}  // namespace lm
