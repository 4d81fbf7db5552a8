// Executors: local std::thread workers, and Slurm (one sbatch per evaluation, polled with squeue/sacct).
#include <sys/wait.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "levelmorph/design.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluation_json.h"

namespace lm {

namespace fs = std::filesystem;

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Task {
  EvalJob job;
  Executor::StartFn started;
  Executor::FinishFn finished;
  std::promise<Evaluation> promise;
  std::string start;  // the warm-start hint its candidates resolved to (resolveStart); empty: cold

  // The result, through the finish callback first: the store records it before anyone waiting sees it.
  void deliver(Evaluation e) {
    if (finished) finished(job, e);
    promise.set_value(std::move(e));
  }
};

}  // namespace

std::string resolveStart(const std::vector<StartCandidate>& candidates, bool* ready) {
  *ready = true;
  for (const StartCandidate& c : candidates) {
    if (c.pending.valid()) {
      if (c.pending.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
        *ready = false;
        return "";
      }
      bool done = false;
      try {
        done = c.pending.get().ok();
      } catch (...) {  // its evaluator's configuration error: no solution
      }
      if (!done) continue;
    }
    std::error_code ec;
    if (!c.workDir.empty() && fs::is_directory(c.workDir, ec)) return c.workDir;
  }
  return "";
}

namespace {

// The first queued task whose warm-start candidates have finished (its hint then set), or end(). A task
// waiting for a candidate is passed over, not waited on: its candidates were submitted before it, so they
// are running or done, and the takers never block each other.
std::deque<std::shared_ptr<Task>>::iterator firstReady(std::deque<std::shared_ptr<Task>>& queue) {
  for (auto it = queue.begin(); it != queue.end(); ++it) {
    bool ready = true;
    const std::string hint = resolveStart((*it)->job.startFrom, &ready);
    if (ready) {
      (*it)->start = hint;
      return it;
    }
  }
  return queue.end();
}

// What both executors share: submit() queues a task and wakes whoever takes tasks (the local workers, the
// Slurm poller), which all wait on cv_ under mu_.
class QueuedExecutor : public Executor {
 public:
  std::shared_future<Evaluation> submit(const EvalJob& job, const StartFn& started, const FinishFn& finished) final {
    auto t = std::make_shared<Task>();
    t->job = job;
    t->started = started;
    t->finished = finished;
    std::shared_future<Evaluation> f = t->promise.get_future().share();
    {
      std::lock_guard lock(mu_);
      queue_.push_back(t);
    }
    cv_.notify_one();
    return f;
  }

 protected:
  // Tells the takers to stop. `dropQueued`: what is still queued is dropped (its futures broken); otherwise
  // the takers may still take it before they stop.
  void stopTakers(bool dropQueued) {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
      if (dropQueued) queue_.clear();
    }
    cv_.notify_all();
  }

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<Task>> queue_;  // submitted, not yet taken
  bool stop_ = false;
};

void prepareDir(const std::string& dir) {
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir, "cannot create the evaluation folder: " + ec.message());
}

class LocalExecutor final : public QueuedExecutor {
 public:
  LocalExecutor(std::shared_ptr<Evaluator> ev, int workers) : ev_(std::move(ev)) {
    if (!ev_) throw Error("executor", "no evaluator");
    for (int i = 0; i < std::max(1, workers); ++i) threads_.emplace_back([this] { work(); });
  }
  ~LocalExecutor() override {
    stopTakers(true);
    for (auto& t : threads_) t.join();
  }
  std::string name() const override { return "local:" + std::to_string(threads_.size()); }

 private:
  void work() {
    for (;;) {
      std::shared_ptr<Task> t;
      {
        std::unique_lock lock(mu_);
        for (;;) {
          if (stop_) return;
          if (auto it = firstReady(queue_); it != queue_.end()) {
            t = *it;
            queue_.erase(it);
            break;
          }
          if (queue_.empty())
            cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
          else  // every queued task waits for a candidate still running: woken when a task here ends;
                // the timeout only guards a candidate that some other executor runs
            cv_.wait_for(lock, std::chrono::seconds(1));
        }
      }
      try {
        prepareDir(t->job.workDir);
        if (t->started) t->started(t->job, "");
        const auto t0 = std::chrono::steady_clock::now();
        Evaluation e;
        try {
          e = t->start.empty() ? ev_->evaluate(t->job.stl, t->job.workDir, t->job.seed)
                               : ev_->evaluateFrom(t->job.stl, t->job.workDir, t->job.seed, StartHint{t->start});
        } catch (const Error&) {
          throw;
        } catch (const std::exception& x) {
          e = Evaluation{};
          e.status = Evaluation::Status::Failed;
          e.reason = std::string("evaluator error: ") + x.what();
        }
        if (e.seconds <= 0) e.seconds = since(t0);
        if (e.workDir.empty()) e.workDir = t->job.workDir;
        t->deliver(std::move(e));
      } catch (...) {
        t->promise.set_exception(std::current_exception());
      }
      // A queued task may have been waiting for this one. Taking the lock first orders this after any
      // taker's readiness check, so a taker that found it unfinished is already waiting and is woken.
      { std::lock_guard lock(mu_); }
      cv_.notify_all();
    }
  }

  std::shared_ptr<Evaluator> ev_;
  std::vector<std::thread> threads_;
};

std::string shellQuote(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

std::string trim(const std::string& s) {
  size_t a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::string tailOf(const std::string& path, size_t n) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::stringstream ss;
  ss << in.rdbuf();
  std::string s = ss.str();
  if (s.size() > n) s = s.substr(s.size() - n);
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return trim(s);
}

class SlurmExecutor final : public QueuedExecutor {
 public:
  SlurmExecutor(SlurmOptions opt, CommandRunner run) : opt_(std::move(opt)), run_(std::move(run)) {
    if (opt_.command.empty()) throw Error("slurm.command", "no evaluation command for the Slurm jobs");
    poller_ = std::thread([this] { poll(); });
  }
  ~SlurmExecutor() override {
    stopTakers(false);  // the poller submits what is queued before it stops
    poller_.join();
  }
  std::string name() const override { return "slurm"; }

 private:
  struct Live {
    std::shared_ptr<Task> task;
    std::string id;
    std::chrono::steady_clock::time_point t0;
    int unknownPolls = 0;
  };

  void fail(const std::shared_ptr<Task>& t, const std::string& reason, double seconds) {
    Evaluation e;
    e.status = Evaluation::Status::Failed;
    e.reason = reason;
    e.seconds = seconds;
    e.workDir = t->job.workDir;
    t->deliver(std::move(e));
  }

  // A job an earlier optimizer process submitted (the store still had it running): wait for it while Slurm
  // lists it queued or running, take its result when it finished with one. False: submit again.
  bool reattach(const std::shared_ptr<Task>& t) {
    const std::string& id = t->job.previousJobId;
    std::string out;
    std::map<std::string, slurm::JobState> states;
    if (run_(opt_.squeue + " -h -o '%i %T' -j " + id, &out) == 0) states = slurm::parseSqueue(out);
    const auto s = states.find(id);
    const bool live =
        s != states.end() && (s->second == slurm::JobState::Queued || s->second == slurm::JobState::Running);
    std::error_code ec;
    if (!live && !fs::exists(fs::path(t->job.workDir) / "result.json", ec)) return false;
    if (t->started) t->started(t->job, id);
    Live l{t, id, std::chrono::steady_clock::now(), 0};
    if (live)
      live_.push_back(l);
    else
      finish(l, slurm::JobState::Completed);
    return true;
  }

  void launch(const std::shared_ptr<Task>& t) {
    try {
      if (!t->job.previousJobId.empty() && reattach(t)) return;
      prepareDir(t->job.workDir);
      const std::string script = (fs::path(t->job.workDir) / "job.sh").string();
      {
        std::ofstream o(script);
        o << slurm::jobScript(opt_, t->job);
        if (!o) throw Error(script, "cannot write the job script");
      }
      std::string out;
      const int rc = run_(opt_.sbatch + " --parsable " + shellQuote(script), &out);
      const std::string id = slurm::parseSubmit(out);
      if (rc != 0 || id.empty()) {
        fail(t, "sbatch failed (exit " + std::to_string(rc) + "): " + trim(out), 0);
        return;
      }
      if (t->started) t->started(t->job, id);
      live_.push_back({t, id, std::chrono::steady_clock::now(), 0});
    } catch (...) {
      t->promise.set_exception(std::current_exception());
    }
  }

  void finish(Live& l, slurm::JobState st) {
    const std::string result = (fs::path(l.task->job.workDir) / "result.json").string();
    std::ifstream in(result);
    if (in) {
      std::stringstream ss;
      ss << in.rdbuf();
      try {
        Evaluation e = evaluationFromJson(ss.str(), result);
        if (e.workDir.empty()) e.workDir = l.task->job.workDir;
        if (e.seconds <= 0) e.seconds = since(l.t0);
        l.task->deliver(std::move(e));
        return;
      } catch (const Error& x) {
        fail(l.task, "slurm job " + l.id + ": " + x.problem(), since(l.t0));
        return;
      }
    }
    const std::string log = tailOf((fs::path(l.task->job.workDir) / "slurm.log").string(), 300);
    fail(l.task,
         "slurm job " + l.id + " ended " + (st == slurm::JobState::Completed ? "COMPLETED" : "FAILED") +
             " without a result" + (log.empty() ? "" : ": " + log),
         since(l.t0));
  }

  void poll() {
    std::unique_lock lock(mu_);
    for (;;) {
      // A job is submitted once its warm-start candidates have finished: it only starts from a complete case.
      while (int(live_.size()) < opt_.maxQueued) {
        auto it = firstReady(queue_);
        if (it == queue_.end()) break;
        auto t = *it;
        queue_.erase(it);
        lock.unlock();
        launch(t);
        lock.lock();
      }
      if (stop_) return;
      if (live_.empty()) {
        if (queue_.empty())
          cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
        else  // waiting for a candidate another executor delivers
          cv_.wait_for(lock, std::chrono::milliseconds(100), [&] { return stop_; });
        continue;
      }
      cv_.wait_for(lock, std::chrono::duration<double>(opt_.pollSeconds), [&] { return stop_; });
      if (stop_) return;
      std::string ids;
      for (const auto& l : live_) ids += (ids.empty() ? "" : ",") + l.id;
      lock.unlock();
      std::string out;
      std::map<std::string, slurm::JobState> states;
      if (run_(opt_.squeue + " -h -o '%i %T' -j " + ids, &out) == 0) states = slurm::parseSqueue(out);
      std::string gone;
      for (const auto& l : live_)
        if (!states.count(l.id)) gone += (gone.empty() ? "" : ",") + l.id;
      std::map<std::string, slurm::JobState> finals;
      if (!gone.empty() && run_(opt_.sacct + " -n -P -X -o JobID,State,ExitCode -j " + gone, &out) == 0)
        finals = slurm::parseSacct(out);
      lock.lock();
      for (auto it = live_.begin(); it != live_.end();) {
        slurm::JobState st = slurm::JobState::Unknown;
        if (auto s = states.find(it->id); s != states.end()) st = s->second;
        if (auto s = finals.find(it->id); s != finals.end()) st = s->second;
        bool done = st == slurm::JobState::Completed || st == slurm::JobState::Failed;
        // Out of squeue and unknown to sacct (no accounting storage) for a few polls: finished.
        if (st == slurm::JobState::Unknown && ++it->unknownPolls >= 3) {
          done = true;
          st = slurm::JobState::Completed;
        }
        if (done) {
          Live l = *it;
          it = live_.erase(it);
          lock.unlock();
          finish(l, st);
          lock.lock();
        } else {
          ++it;
        }
      }
    }
  }

  SlurmOptions opt_;
  CommandRunner run_;
  std::thread poller_;
  std::vector<Live> live_;
};

}  // namespace

std::unique_ptr<Executor> makeLocalExecutor(std::shared_ptr<Evaluator> evaluator, int workers) {
  return std::make_unique<LocalExecutor>(std::move(evaluator), workers);
}

std::unique_ptr<Executor> makeSlurmExecutor(const SlurmOptions& opt, CommandRunner run) {
  return std::make_unique<SlurmExecutor>(opt, std::move(run));
}

CommandRunner systemCommandRunner() {
  return [](const std::string& command, std::string* out) {
    FILE* p = popen((command + " 2>&1").c_str(), "r");
    if (!p) return -1;
    std::string s;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) s.append(buf, n);
    const int st = pclose(p);
    if (out) *out = s;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  };
}

namespace slurm {

std::string jobScript(const SlurmOptions& opt, const EvalJob& job) {
  std::ostringstream s;
  s << "#!/bin/bash\n";
  s << "#SBATCH --job-name=lm-" << job.shapeId << "\n";
  s << "#SBATCH --output=" << (fs::path(job.workDir) / "slurm.log").string() << "\n";
  s << "#SBATCH --chdir=" << job.workDir << "\n";
  s << "#SBATCH --ntasks=1\n";
  s << "#SBATCH --cpus-per-task=" << opt.cpus << "\n";
  if (!opt.time.empty()) s << "#SBATCH --time=" << opt.time << "\n";
  if (!opt.memory.empty()) s << "#SBATCH --mem=" << opt.memory << "\n";
  if (!opt.partition.empty()) s << "#SBATCH --partition=" << opt.partition << "\n";
  if (!opt.account.empty()) s << "#SBATCH --account=" << opt.account << "\n";
  if (!opt.extra.empty()) s << opt.extra << (opt.extra.back() == '\n' ? "" : "\n");
  s << "set -u\n";
  s << "export OMP_NUM_THREADS=" << opt.cpus << "\n";
  // A warm start from a finished case (levelmorph's --eval-one reads it as --start-from); the executor
  // writes the script once the candidates have finished, so they resolve here.
  bool ready = true;
  const std::string startFrom = resolveStart(job.startFrom, &ready);
  if (ready && !startFrom.empty()) s << "export LM_START_FROM=" << shellQuote(startFrom) << "\n";
  s << opt.command << " " << shellQuote(job.stl) << " " << shellQuote(job.workDir) << " " << job.seed << "\n";
  return s.str();
}

std::string parseSubmit(const std::string& out) {
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    line = trim(line);
    const std::string key = "Submitted batch job ";
    if (auto p = line.find(key); p != std::string::npos) return trim(line.substr(p + key.size()));
    // --parsable: "1234" or "1234;cluster"
    const std::string id = line.substr(0, line.find(';'));
    if (!id.empty() && id.find_first_not_of("0123456789_") == std::string::npos) return id;
  }
  return "";
}

JobState parseState(const std::string& raw) {
  std::string s = trim(raw);
  s = s.substr(0, s.find(' '));  // "CANCELLED by 0"
  if (s == "PENDING" || s == "CONFIGURING" || s == "REQUEUED" || s == "RESIZING" || s == "SUSPENDED" ||
      s == "REQUEUE_HOLD" || s == "REQUEUE_FED")
    return JobState::Queued;
  if (s == "RUNNING" || s == "COMPLETING" || s == "STAGE_OUT" || s == "SIGNALING") return JobState::Running;
  if (s == "COMPLETED") return JobState::Completed;
  if (s == "FAILED" || s == "CANCELLED" || s == "TIMEOUT" || s == "NODE_FAIL" || s == "OUT_OF_MEMORY" ||
      s == "BOOT_FAIL" || s == "DEADLINE" || s == "PREEMPTED" || s == "REVOKED")
    return JobState::Failed;
  return JobState::Unknown;
}

std::map<std::string, JobState> parseSqueue(const std::string& out) {
  std::map<std::string, JobState> m;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string id, st;
    if (ls >> id >> st && id.find_first_not_of("0123456789_[]-") == std::string::npos) m[id] = parseState(st);
  }
  return m;
}

std::map<std::string, JobState> parseSacct(const std::string& out) {
  std::map<std::string, JobState> m;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    const auto a = line.find('|');
    if (a == std::string::npos) continue;
    const std::string id = trim(line.substr(0, a));
    const auto b = line.find('|', a + 1);
    const std::string st = line.substr(a + 1, b == std::string::npos ? std::string::npos : b - a - 1);
    if (id.empty() || id.find('.') != std::string::npos) continue;  // steps: 1234.batch
    JobState s = parseState(st);
    if (s == JobState::Completed && b != std::string::npos) {
      const std::string code = trim(line.substr(b + 1));
      if (!code.empty() && code != "0:0") s = JobState::Failed;
    }
    m[id] = s;
  }
  return m;
}

}  // namespace slurm

}  // namespace lm
