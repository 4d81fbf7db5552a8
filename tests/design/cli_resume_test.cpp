// `levelmorph optimize` killed with SIGKILL in the middle and run again continues the same run: the
// result equals an uninterrupted run with the same seed, with no evaluation lost or repeated.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "levelmorph/error.h"
#include "levelmorph/store.h"
#include "test_support.h"

extern char** environ;

namespace lm {
namespace {

namespace fs = std::filesystem;

std::string optimizeArgs(const std::string& run, const std::string& ref) {
  return "optimize cylinder:r=0.5,h=1 cone:r=0.5,h=1 box:size=1 -o " + run +
         " --objective symmetric_difference --reference " + ref +
         " --eval-res 28 --res 24 --frames 5 --max-generations 3 --explore 0 --seed 3 -j 2 -q --no-report";
}

// The run table and the best line: everything the command prints except the counts of this call.
std::string resultLines(const std::string& out) {
  std::string keep, line;
  std::stringstream ss(out);
  while (std::getline(ss, line))
    if (line.find("evaluations run") == std::string::npos && line.rfind("wrote", 0) != 0)
      keep += line.substr(0, line.find("): /")) + "\n";  // the best line ends in the run's own folder
  return keep;
}

int64_t doneCount(const std::string& db) {
  if (!fs::exists(db)) return 0;
  try {
    EvalStore st(db);
    int64_t n = 0;
    for (const auto& s : st.shapes()) n += s.status == ShapeStatus::Done;
    return n;
  } catch (const Error&) {
    return 0;
  }
}

TEST(CliResume, KilledRunResumesToTheSameResult) {
  if (!fs::exists(LM_CLI)) GTEST_SKIP() << "build the levelmorph target first (" << LM_CLI << ")";
  const std::string dir = test::tempDir("cli_resume");
  const std::string ref = (fs::path(dir) / "ref.stl").string();
  ASSERT_EQ(test::runCli("extract sphere:r=0.5 --res 40 -o " + ref), 0);
  const std::string full = (fs::path(dir) / "full").string(), cut = (fs::path(dir) / "cut").string();

  std::string outFull;
  ASSERT_EQ(test::runCli(optimizeArgs(full, ref), &outFull), 0) << outFull;

  // Start the same run elsewhere and kill -9 it once some evaluations are stored.
  const std::string cmd = "exec " + std::string(LM_CLI) + " " + optimizeArgs(cut, ref) + " >/dev/null 2>&1";
  pid_t pid = 0;
  const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
  ASSERT_EQ(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ), 0);
  const std::string db = (fs::path(cut) / "store.sqlite").string();
  const auto t0 = std::chrono::steady_clock::now();
  bool exited = false;
  int status = 0;
  while (doneCount(db) < 15) {
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    ASSERT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(300));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_FALSE(exited) << "the run finished before it could be interrupted";
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status));
  const int64_t before = doneCount(db);

  std::string outResumed;
  ASSERT_EQ(test::runCli(optimizeArgs(cut, ref), &outResumed), 0) << outResumed;
  EXPECT_EQ(resultLines(outResumed), resultLines(outFull)) << outResumed << "\n---\n" << outFull;
  EXPECT_NE(outResumed.find(" reused from an earlier run"), std::string::npos);

  EvalStore a((fs::path(full) / "store.sqlite").string()), b(db);
  const auto sa = a.shapes(), sb = b.shapes();
  ASSERT_EQ(sa.size(), sb.size());
  int attemptsOverOne = 0;
  for (size_t i = 0; i < sa.size(); ++i) {
    EXPECT_EQ(sa[i].hash, sb[i].hash) << i;
    EXPECT_EQ(sa[i].objectives, sb[i].objectives) << i;
    EXPECT_EQ(sb[i].status, ShapeStatus::Done);
    attemptsOverOne += sb[i].attempts > 1;
  }
  // Only evaluations that were running at the kill were done again (at most one per worker).
  EXPECT_LE(attemptsOverOne, 2);
  EXPECT_GE(before, 15);
  // The CSV export of the store: one line per shape.
  const std::string csv = (fs::path(dir) / "shapes.csv").string();
  std::string out;
  ASSERT_EQ(test::runCli("optimize -o " + cut + " --export-csv " + csv, &out), 0) << out;
  std::ifstream in(csv);
  int lines = 0;
  std::string line;
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, int(sb.size()) + 1);
  // The report command on the resumed run.
  ASSERT_EQ(test::runCli("report " + cut, &out), 0) << out;
  EXPECT_TRUE(fs::exists(fs::path(cut) / "report.html"));
}

// The progress line of a two-objective run names the best shape of each objective, not only objective 1's
// (a film-cooling run showed eta's best and never mdot's).
TEST(CliProgress, TwoObjectiveRunShowsTheBestOfEach) {
  if (!fs::exists(LM_CLI)) GTEST_SKIP() << "build the levelmorph target first (" << LM_CLI << ")";
  const std::string dir = test::tempDir("cli_progress");
  std::string out;
  ASSERT_EQ(test::runCli("optimize cylinder:r=0.5,h=1 cone:r=0.5,h=1 box:size=1 -o " + dir +
                             "/run --objective volume:max --objective area --eval-res 24 --res 20 --frames 3"
                             " --max-generations 1 --explore 0 --seed 1 -j 1 --no-report",
                         &out),
            0)
      << out;
  std::string last;  // the final progress line (stage "done")
  std::stringstream ss(out);
  for (std::string line; std::getline(ss, line);)
    if (line.find(" cache hits; best ") != std::string::npos) last = line;
  EXPECT_NE(last.find("; best volume "), std::string::npos) << last;
  EXPECT_NE(last.find(", area "), std::string::npos) << last;
}

}  // namespace
}  // namespace lm
