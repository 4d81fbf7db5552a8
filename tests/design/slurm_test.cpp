// Slurm executor: job scripts, sbatch/squeue/sacct parsing, and the polling loop against canned output
// (a fake sbatch that runs the job script itself).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "levelmorph/design.h"
#include "levelmorph/error.h"
#include "test_support.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

TEST(Slurm, JobScript) {
  SlurmOptions o;
  o.command = "/opt/lm/levelmorph optimize --solver geometric --eval-one";
  o.partition = "short";
  o.memory = "2G";
  o.cpus = 4;
  o.extra = "#SBATCH --qos=low";
  EvalJob j{42, "/run/paths/g01/frames/frame_003.stl", "/run/evals/42", 1234};
  const std::string s = slurm::jobScript(o, j);
  EXPECT_EQ(s.rfind("#!/bin/bash\n", 0), 0u);
  for (const char* want :
       {"#SBATCH --job-name=lm-42\n", "#SBATCH --output=/run/evals/42/slurm.log\n", "#SBATCH --chdir=/run/evals/42\n",
        "#SBATCH --cpus-per-task=4\n", "#SBATCH --mem=2G\n", "#SBATCH --partition=short\n", "#SBATCH --time=01:00:00\n",
        "#SBATCH --qos=low\n", "export OMP_NUM_THREADS=4\n",
        "/opt/lm/levelmorph optimize --solver geometric --eval-one "
        "'/run/paths/g01/frames/frame_003.stl' '/run/evals/42' 1234\n"})
    EXPECT_NE(s.find(want), std::string::npos) << want << "\n" << s;
  EXPECT_EQ(s.find("--account"), std::string::npos);
}

TEST(Slurm, ParseSubmit) {
  EXPECT_EQ(slurm::parseSubmit("Submitted batch job 1234\n"), "1234");
  EXPECT_EQ(slurm::parseSubmit("77\n"), "77");
  EXPECT_EQ(slurm::parseSubmit("77;cluster1\n"), "77");
  EXPECT_EQ(slurm::parseSubmit("sbatch: error: Batch job submission failed: Invalid partition name specified\n"), "");
  EXPECT_EQ(slurm::parseSubmit(""), "");
}

TEST(Slurm, ParseSqueueAndSacct) {
  const auto q = slurm::parseSqueue("101 PENDING\n102 RUNNING\n103 COMPLETING\n  \ngarbage line here\n");
  ASSERT_EQ(q.size(), 3u);
  EXPECT_EQ(q.at("101"), slurm::JobState::Queued);
  EXPECT_EQ(q.at("102"), slurm::JobState::Running);
  EXPECT_EQ(q.at("103"), slurm::JobState::Running);
  const auto a = slurm::parseSacct(
      "104|COMPLETED|0:0\n104.batch|COMPLETED|0:0\n105|FAILED|1:0\n106|CANCELLED by 0|0:15\n107|TIMEOUT|0:0\n"
      "108|OUT_OF_MEMORY|0:125\n109|COMPLETED|2:0\n110|RUNNING|0:0\n");
  EXPECT_EQ(a.at("104"), slurm::JobState::Completed);
  EXPECT_EQ(a.count("104.batch"), 0u);
  EXPECT_EQ(a.at("105"), slurm::JobState::Failed);
  EXPECT_EQ(a.at("106"), slurm::JobState::Failed);
  EXPECT_EQ(a.at("107"), slurm::JobState::Failed);
  EXPECT_EQ(a.at("108"), slurm::JobState::Failed);
  EXPECT_EQ(a.at("109"), slurm::JobState::Failed);  // exit code 2
  EXPECT_EQ(a.at("110"), slurm::JobState::Running);
}

TEST(Slurm, EvaluationJsonRoundTrip) {
  Evaluation e;
  e.status = Evaluation::Status::Done;
  e.objectives = {{"cd", 0.4512345678901234}, {"mdot", 1e-3}};
  e.diagnostics = {{"cells", 12345}};
  e.note = "Cd not converged";
  e.seconds = 12.5;
  e.workDir = "/w";
  const Evaluation r = evaluationFromJson(evaluationToJson(e), "x");
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.objectives, e.objectives);
  EXPECT_EQ(r.diagnostics, e.diagnostics);
  EXPECT_EQ(r.note, e.note);
  EXPECT_THROW(evaluationFromJson("[1,2]", "x"), Error);
  const Evaluation f = evaluationFromJson("{\"status\":\"failed\",\"reason\":\"diverged\"}", "x");
  EXPECT_FALSE(f.ok());
  EXPECT_EQ(f.reason, "diverged");
}

// A fake cluster: sbatch runs the script at once (in the background of the test's view: state goes
// PENDING -> RUNNING -> gone from squeue), squeue/sacct answer from the canned states.
struct FakeSlurm {
  std::mutex mu;
  int next = 500;
  std::map<std::string, int> polls;          // squeue calls seen per job
  std::map<std::string, std::string> final;  // sacct state once gone
  std::vector<std::string> commands;
  int run(const std::string& cmd, std::string* out) {
    std::lock_guard lock(mu);
    commands.push_back(cmd);
    if (cmd.rfind("sbatch --parsable ", 0) == 0) {
      std::string script = cmd.substr(18);
      const std::string id = std::to_string(next++);
      // The script's own command line decides the outcome; run it as Slurm would (cwd = --chdir).
      const std::string work = fs::path(script.substr(1, script.size() - 2)).parent_path().string();
      const int rc = std::system(("cd '" + work + "' && bash " + script + " > slurm.log 2>&1").c_str());
      final[id] = rc == 0 ? "COMPLETED|0:0" : "FAILED|1:0";
      polls[id] = 0;
      *out = id + "\n";
      return 0;
    }
    if (cmd.rfind("squeue ", 0) == 0) {
      std::string ids = cmd.substr(cmd.find("-j ") + 3), s;
      std::stringstream ss(ids);
      std::string id;
      while (std::getline(ss, id, ',')) {
        const int n = polls[id]++;
        if (n == 0)
          s += id + " PENDING\n";
        else if (n == 1)
          s += id + " RUNNING\n";
      }
      *out = s;
      return 0;
    }
    if (cmd.rfind("sacct ", 0) == 0) {
      std::string ids = cmd.substr(cmd.find("-j ") + 3), s;
      std::stringstream ss(ids);
      std::string id;
      while (std::getline(ss, id, ','))
        if (final.count(id)) s += id + "|" + final[id] + "\n" + id + ".batch|" + final[id] + "\n";
      *out = s;
      return 0;
    }
    *out = "unknown command";
    return 127;
  }
};

// The Slurm executor on the fake cluster, running `sh evalScript` per job and polling fast.
std::unique_ptr<Executor> fakeExecutor(const std::shared_ptr<FakeSlurm>& fake, const std::string& evalScript) {
  SlurmOptions so;
  so.command = "sh " + evalScript;
  so.pollSeconds = 0.01;
  return makeSlurmExecutor(so, [fake](const std::string& c, std::string* out) { return fake->run(c, out); });
}

TEST(Slurm, ExecutorSubmitsPollsAndReadsResults) {
  const std::string dir = test::tempDir("slurm_exec");
  // The "evaluator": writes result.json from the STL's size; fails for a shape named bad.stl.
  const std::string evalScript = (fs::path(dir) / "eval.sh").string();
  {
    std::ofstream o(evalScript);
    o << "#!/bin/sh\n"
         "case \"$1\" in *bad.stl) echo 'mesh failed' >&2; exit 3;; esac\n"
         "n=$(wc -c < \"$1\")\n"
         "printf '{\"status\":\"done\",\"objectives\":{\"size\":%s,\"seed\":%s}}' \"$n\" \"$3\" > \"$2/result.json\"\n";
  }
  for (const char* f : {"a.stl", "bb.stl", "bad.stl"}) {
    std::ofstream o((fs::path(dir) / f).string());
    o << std::string(f[0] == 'a' ? 10 : 20, 'x');
  }
  auto fake = std::make_shared<FakeSlurm>();
  auto ex = fakeExecutor(fake, evalScript);
  std::mutex mu;
  std::map<int64_t, std::string> started;
  std::map<int64_t, Evaluation> finished;
  std::vector<std::shared_future<Evaluation>> fs_;
  int64_t id = 1;
  for (const char* f : {"a.stl", "bb.stl", "bad.stl"}) {
    EvalJob j{id, (fs::path(dir) / f).string(), (fs::path(dir) / ("evals/" + std::to_string(id))).string(),
              uint64_t(100 + id)};
    fs_.push_back(ex->submit(
        j,
        [&](const EvalJob& jj, const std::string& jobId) {
          std::lock_guard l(mu);
          started[jj.shapeId] = jobId;
        },
        [&](const EvalJob& jj, const Evaluation& e) {
          std::lock_guard l(mu);
          finished[jj.shapeId] = e;
        }));
    ++id;
  }
  const Evaluation a = fs_[0].get(), b = fs_[1].get(), bad = fs_[2].get();
  ASSERT_TRUE(a.ok()) << a.reason;
  EXPECT_EQ(a.objectives.at("size"), 10);
  EXPECT_EQ(a.objectives.at("seed"), 101);
  ASSERT_TRUE(b.ok()) << b.reason;
  EXPECT_EQ(b.objectives.at("size"), 20);
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.reason.find("ended FAILED without a result"), std::string::npos) << bad.reason;
  EXPECT_NE(bad.reason.find("mesh failed"), std::string::npos) << bad.reason;  // tail of slurm.log
  EXPECT_EQ(started.size(), 3u);
  EXPECT_EQ(started.at(1), "500");
  EXPECT_EQ(finished.size(), 3u);
  // The batch script was written into the work folder and names the log there.
  std::ifstream js((fs::path(dir) / "evals/1/job.sh").string());
  std::stringstream ss;
  ss << js.rdbuf();
  EXPECT_NE(ss.str().find("#SBATCH --output=" + (fs::path(dir) / "evals/1/slurm.log").string()), std::string::npos);
}

// Issue 15: warm starts on Slurm. A job whose candidates are still running is not submitted until they have
// finished; its script then exports the first that finished done as LM_START_FROM (a failed candidate is
// skipped), so a job only ever starts from a complete case.
TEST(Slurm, WarmStartsWaitForFinishedCandidates) {
  const std::string dir = test::tempDir("slurm_warm");
  const std::string evalScript = (fs::path(dir) / "eval.sh").string();
  {
    std::ofstream o(evalScript);
    // ready = 1 when the hinted case already holds its result.json as the job runs.
    o << "#!/bin/sh\n"
         "case \"$1\" in *bad.stl) exit 3;; esac\n"
         "ready=0; [ -n \"$LM_START_FROM\" ] && [ -f \"$LM_START_FROM/result.json\" ] && ready=1\n"
         "printf '{\"status\":\"done\",\"objectives\":{\"ready\":%s},\"started_from\":\"%s\"}' \"$ready\" "
         "\"$LM_START_FROM\" > \"$2/result.json\"\n";
  }
  for (const char* f : {"a.stl", "bad.stl", "c.stl"}) std::ofstream((fs::path(dir) / f).string()) << "x";
  auto fake = std::make_shared<FakeSlurm>();
  auto ex = fakeExecutor(fake, evalScript);
  auto work = [&](int id) { return (fs::path(dir) / ("evals/" + std::to_string(id))).string(); };
  auto submit = [&](int id, const char* stl, std::vector<StartCandidate> from) {
    EvalJob j{id, (fs::path(dir) / stl).string(), work(id), uint64_t(id)};
    j.startFrom = std::move(from);
    return ex->submit(j, {}, {});
  };
  const auto f1 = submit(1, "a.stl", {});
  const auto f2 = submit(2, "bad.stl", {{1, work(1), f1}});
  const auto f3 = submit(3, "c.stl", {{2, work(2), f2}, {1, work(1), f1}});
  const Evaluation e1 = f1.get(), e2 = f2.get(), e3 = f3.get();
  ASSERT_TRUE(e1.ok()) << e1.reason;
  EXPECT_TRUE(e1.startedFrom.empty());
  EXPECT_FALSE(e2.ok());
  ASSERT_TRUE(e3.ok()) << e3.reason;
  EXPECT_EQ(e3.startedFrom, work(1));  // job 2 failed: the next candidate
  EXPECT_EQ(e3.objectives.at("ready"), 1);
  std::ifstream js(work(2) + "/job.sh");
  std::stringstream ss;
  ss << js.rdbuf();
  EXPECT_NE(ss.str().find("export LM_START_FROM='" + work(1) + "'\n"), std::string::npos) << ss.str();
}

// Resuming a run whose Slurm jobs outlived the optimizer: a job still queued or running is waited for, a
// finished one with a result is read, and only a job that left nothing is submitted again.
TEST(Slurm, ResumeReattachesToJobsInsteadOfResubmitting) {
  const std::string dir = test::tempDir("slurm_reattach");
  const std::string evalScript = (fs::path(dir) / "eval.sh").string();
  {
    std::ofstream o(evalScript);
    o << "#!/bin/sh\nprintf '{\"status\":\"done\",\"objectives\":{\"v\":3}}' > \"$2/result.json\"\n";
  }
  std::ofstream((fs::path(dir) / "s.stl").string()) << "x";
  auto writeResult = [&](int64_t id, double v) {
    fs::create_directories(fs::path(dir) / "evals" / std::to_string(id));
    std::ofstream((fs::path(dir) / "evals" / std::to_string(id) / "result.json").string())
        << "{\"status\":\"done\",\"objectives\":{\"v\":" << v << "}}";
  };
  auto fake = std::make_shared<FakeSlurm>();
  fake->final["77"] = "COMPLETED|0:0";  // 77: still queued (PENDING, RUNNING, then gone), writes v = 1
  writeResult(1, 1);                    // (its result is there when it leaves squeue)
  fake->polls["78"] = 5;                // 78: already gone from squeue, its result is there (v = 2)
  writeResult(2, 2);
  fake->polls["79"] = 5;  // 79: gone, nothing written (killed): submitted again, v = 3
  auto ex = fakeExecutor(fake, evalScript);
  std::mutex mu;
  std::map<int64_t, std::string> started;
  std::vector<std::shared_future<Evaluation>> f;
  const char* previous[] = {"77", "78", "79"};
  for (int64_t id = 1; id <= 3; ++id) {
    EvalJob j{id, (fs::path(dir) / "s.stl").string(), (fs::path(dir) / "evals" / std::to_string(id)).string(), 0};
    j.previousJobId = previous[id - 1];
    f.push_back(ex->submit(j,
                           [&](const EvalJob& jj, const std::string& jobId) {
                             std::lock_guard l(mu);
                             started[jj.shapeId] = jobId;
                           },
                           {}));
  }
  for (int k = 0; k < 3; ++k) {
    const Evaluation e = f[size_t(k)].get();
    ASSERT_TRUE(e.ok()) << e.reason;
    EXPECT_EQ(e.objectives.at("v"), k + 1);
  }
  EXPECT_EQ(started.at(1), "77");
  EXPECT_EQ(started.at(2), "78");
  EXPECT_EQ(started.at(3), "500");  // the only new submission
  int sbatch = 0;
  for (const auto& c : fake->commands) sbatch += c.rfind("sbatch ", 0) == 0;
  EXPECT_EQ(sbatch, 1);
}

// Marking a shape running again under the same job id (re-attaching) is not a new attempt.
TEST(Slurm, ReattachIsNotANewAttempt) {
  const std::string dir = test::tempDir("slurm_attempts");
  EvalStore st(dir + "/store.sqlite");
  Lineage l;
  l.generation = 1;
  l.phase = "ga";
  l.path = "A->B";
  bool inserted = false;
  const ShapeRecord r = st.findOrInsert("00000000000000ab", l, &inserted);
  EXPECT_TRUE(inserted);
  st.markRunning(r.id, dir + "/evals/1", "77");
  EXPECT_EQ(st.resetRunning(), 1);
  EXPECT_EQ(st.get(r.id)->jobId, "77");  // kept, so a resumed run can look for it
  st.markRunning(r.id, dir + "/evals/1", "77");
  EXPECT_EQ(st.get(r.id)->attempts, 1);
  st.resetRunning();
  st.markRunning(r.id, dir + "/evals/1", "501");
  EXPECT_EQ(st.get(r.id)->attempts, 2);
  EXPECT_EQ(st.get(r.id)->jobId, "501");
}

}  // namespace
}  // namespace lm
