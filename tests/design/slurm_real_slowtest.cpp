// The Slurm executor against a real single-node Slurm (Debian's slurm-wlm): the test writes its own
// slurm.conf (own ports, spool and state under a temp folder), starts munged when none is running,
// slurmctld and slurmd, runs `levelmorph optimize --executor slurm`, compares with a local run, and stops
// the daemons it started. Skipped when slurm-wlm / munge are not installed or the test is not root.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "levelmorph/store.h"
#include "test_support.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

std::string sh(const std::string& cmd, int* rc = nullptr) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  if (!p) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = pclose(p);
  if (rc) *rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
  return out;
}

pid_t readPid(const std::string& f) {
  std::ifstream in(f);
  pid_t p = 0;
  in >> p;
  return p;
}

struct Cluster {
  std::string dir, conf;
  std::vector<std::string> pidFiles;
  ~Cluster() {
    for (auto f = pidFiles.rbegin(); f != pidFiles.rend(); ++f)  // slurmd, slurmctld, then munged
      if (pid_t p = readPid(*f); p > 0) kill(p, SIGTERM);
  }
};

TEST(SlurmReal, OptimizeRunsEachEvaluationAsABatchJob) {
  for (const char* b : {"/usr/sbin/slurmctld", "/usr/sbin/slurmd", "/usr/bin/sbatch", "/usr/sbin/munged"})
    if (!fs::exists(b)) GTEST_SKIP() << b << " missing (apt-get install slurm-wlm munge)";
  if (geteuid() != 0) GTEST_SKIP() << "starting slurmctld/slurmd needs root";
  if (!fs::exists(LM_CLI)) GTEST_SKIP() << "build the levelmorph target first";
  Cluster c;
  c.dir = test::tempDir("slurm_real");
  for (const char* d : {"spool", "state", "log"}) fs::create_directories(fs::path(c.dir) / d);
  // munged: reuse a running one, else start it (the Debian package ships /etc/munge/munge.key).
  int rc = 0;
  sh("munge -n | unmunge", &rc);
  if (rc != 0) {
    fs::create_directories("/run/munge");
    sh("chown munge:munge /run/munge; su -s /bin/sh munge -c /usr/sbin/munged || /usr/sbin/munged --force");
    sh("munge -n | unmunge", &rc);
    ASSERT_EQ(rc, 0) << "munged did not start";
    c.pidFiles.push_back("/run/munge/munged.pid");  // stopped again at the end
  }
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  std::random_device rd;
  const int port = 20000 + int(rd() % 20000);
  c.conf = (fs::path(c.dir) / "slurm.conf").string();
  {
    std::ofstream o(c.conf);
    o << "ClusterName=lmtest\nSlurmctldHost=" << host << "\nSlurmctldPort=" << port << "\nSlurmdPort=" << port + 1
      << "\nSlurmUser=root\nAuthType=auth/munge\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n"
         "SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\nJobAcctGatherType=jobacct_gather/none\n"
         "AccountingStorageType=accounting_storage/none\nReturnToService=2\nMpiDefault=none\n"
      << "StateSaveLocation=" << c.dir << "/state\nSlurmdSpoolDir=" << c.dir << "/spool\n"
      << "SlurmctldPidFile=" << c.dir << "/slurmctld.pid\nSlurmdPidFile=" << c.dir << "/slurmd.pid\n"
      << "SlurmctldLogFile=" << c.dir << "/log/slurmctld.log\nSlurmdLogFile=" << c.dir << "/log/slurmd.log\n"
      << "NodeName=" << host << " CPUs=" << std::thread::hardware_concurrency() << " State=UNKNOWN\n"
      << "PartitionName=lmtest Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n";
  }
  const std::string env = "SLURM_CONF=" + c.conf + " ";
  c.pidFiles.push_back(c.dir + "/slurmctld.pid");
  c.pidFiles.push_back(c.dir + "/slurmd.pid");
  ASSERT_EQ((sh(env + "/usr/sbin/slurmctld -c -f " + c.conf, &rc), rc), 0);
  ASSERT_EQ((sh(env + "/usr/sbin/slurmd -f " + c.conf, &rc), rc), 0);
  bool idle = false;
  for (int i = 0; i < 100 && !idle; ++i) {
    idle = sh(env + "sinfo -h -o %t").find("idle") != std::string::npos;
    if (!idle) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  ASSERT_TRUE(idle) << sh("cat " + c.dir + "/log/slurmctld.log " + c.dir + "/log/slurmd.log | tail -20");

  const std::string ref = c.dir + "/ref.stl";
  ASSERT_EQ(test::runCli("extract sphere:r=0.5 --res 32 -o " + ref), 0);
  const std::string args =
      " cylinder:r=0.5,h=1 cone:r=0.5,h=1 box:size=1 --objective symmetric_difference --reference " + ref +
      " --eval-res 24 --res 20 --frames 4 --max-generations 1 --explore 0 -q --no-report";
  std::string out;
  ASSERT_EQ(test::runCli("optimize -o " + c.dir + "/local" + args, &out), 0) << out;
  setenv("SLURM_CONF", c.conf.c_str(), 1);
  ASSERT_EQ(test::runCli("optimize -o " + c.dir + "/slurm --executor slurm --slurm-poll 0.3" + args, &out), 0) << out;
  unsetenv("SLURM_CONF");
  EvalStore a(c.dir + "/local/store.sqlite"), b(c.dir + "/slurm/store.sqlite");
  const auto sa = a.shapes(), sb = b.shapes();
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t i = 0; i < sa.size(); ++i) {
    EXPECT_EQ(sb[i].status, ShapeStatus::Done) << sb[i].reason;
    EXPECT_FALSE(sb[i].jobId.empty());
    EXPECT_EQ(sa[i].objectives, sb[i].objectives);
    EXPECT_TRUE(fs::exists(fs::path(sb[i].workDir) / "slurm.log"));
  }

  // Resume against the real queue: kill -9 the optimiser while its jobs wait in Slurm (each held 4 s by
  // --begin), run it again, and every job that was queued at the kill must be the one its shape finishes
  // with (re-attached, not submitted again).
  const std::string resumeArgs = "optimize -o " + c.dir + "/resume --executor slurm --slurm-poll 0.3" + args +
                                 " --slurm-extra '#SBATCH --begin=now+4'";
  const pid_t pid =
      pid_t(std::stol(sh("cd " + c.dir + " && (" + env + LM_CLI + " " + resumeArgs + " > first.log 2>&1 & echo $!)")));
  // Kill once the queue has stopped growing (every submission of the generation stored), well inside
  // the 4 s hold, so that no sbatch is cut between submitting and recording its job id.
  std::string queued;
  for (int i = 0, stable = 0; i < 300 && stable < 8; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const std::string now = sh(env + "squeue -h -o %i");
    stable = !now.empty() && now == queued ? stable + 1 : 0;
    queued = now;
  }
  ASSERT_FALSE(queued.empty()) << sh("cat " + c.dir + "/first.log");
  kill(pid, SIGKILL);
  queued = sh(env + "squeue -h -o %i");
  setenv("SLURM_CONF", c.conf.c_str(), 1);
  ASSERT_EQ(test::runCli(resumeArgs, &out), 0) << out;
  unsetenv("SLURM_CONF");
  EvalStore r(c.dir + "/resume/store.sqlite");
  const auto sr = r.shapes();
  ASSERT_EQ(sr.size(), sa.size());
  std::set<std::string> finalJobs;
  for (size_t i = 0; i < sr.size(); ++i) {
    EXPECT_EQ(sr[i].status, ShapeStatus::Done) << sr[i].reason;
    EXPECT_EQ(sr[i].objectives, sa[i].objectives);
    finalJobs.insert(sr[i].jobId);
  }
  std::istringstream ids(queued);
  int reattached = 0;
  for (std::string id; ids >> id; ++reattached)
    EXPECT_TRUE(finalJobs.count(id)) << "job " << id << " was submitted again";
  EXPECT_GT(reattached, 0) << "no job was queued at the kill: the test did not exercise re-attaching";
}

}  // namespace
}  // namespace lm
