// The optimiser's bookkeeping (run_book.h): the run folder, the store, nodes, shapes met, evaluations.
#include "run_book.h"

#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <limits>

#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/run_config.h"

namespace lm {

namespace fs = std::filesystem;

RunLock::RunLock(const std::string& path) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT, 0644);
  if (fd_ < 0) throw Error(path, "cannot create the run lock");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    throw Error(fs::path(path).parent_path().string(), "another levelmorph optimize is running in this folder");
  }
}

RunLock::~RunLock() {
  ::flock(fd_, LOCK_UN);
  ::close(fd_);
}

RunBook::RunBook(const OptimizeOptions& opt, Evaluator& ev, Executor& ex) : opt_(opt), ex_(ex) {
  std::error_code ec;
  fs::create_directories(fs::path(opt_.runDir) / "paths", ec);
  fs::create_directories(fs::path(opt_.runDir) / "evals", ec);
  if (ec) throw Error(opt_.runDir, "cannot create the run folder: " + ec.message());
  lock_ = std::make_unique<RunLock>((fs::path(opt_.runDir) / "lock").string());
  store_ = std::make_unique<EvalStore>((fs::path(opt_.runDir) / "store.sqlite").string());
  const bool newRun = !store_->meta("config");
  checkConfig(ev.name());
  // Ties are decided on objective 1, so its own measured spread is the default.
  settleTieTolerance(newRun, ev.repeatability(opt_.objectives.front().name));  // validated: not empty
  hints_ = ev.takesStartHints();
  resetRunning_ = store_->resetRunning();
}

void RunBook::settleTieTolerance(bool newRun, double evaluatorRepeatability) {
  if (const auto stored = store_->meta("tie_tolerance")) {
    const double t = std::stod(*stored);
    if (opt_.tieTolerance >= 0 && std::fabs(opt_.tieTolerance - t) > 1e-12)
      throw Error(opt_.runDir, "holds a run with tie tolerance " + *stored +
                                   "; resume it with the same (or none given) or use another -o");
    tieTolerance_ = t;
    return;
  }
  tieTolerance_ = opt_.tieTolerance >= 0 ? opt_.tieTolerance : (newRun ? evaluatorRepeatability : 0.0);
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", tieTolerance_);
  store_->setMeta("tie_tolerance", b);
}

std::vector<StartCandidate> RunBook::startCandidates(const std::vector<int64_t>& near, int64_t self) const {
  std::vector<StartCandidate> out;
  if (!hints_) return out;  // no hints: no job waits for another
  std::set<int64_t> seen{self};
  for (int64_t id : near) {
    if (!id || !seen.insert(id).second) continue;
    if (auto f = inflight_.find(id); f != inflight_.end())
      out.push_back({id, (fs::path(opt_.runDir) / "evals" / std::to_string(id)).string(), f->second});
    else if (auto k = known_.find(id); k != known_.end() && k->second.ok() && !k->second.workDir.empty())
      out.push_back({id, k->second.workDir, {}});
  }
  return out;
}

void RunBook::checkConfig(const std::string& evaluatorName) {
  const RunConfig config = RunConfig::of(opt_, evaluatorName);
  const std::string text = config.toJson();
  if (auto old = store_->meta("config")) {
    if (*old != text) {
      std::string diff;
      for (const auto& k : config.differingKeys(*old)) diff += (diff.empty() ? "" : ", ") + k;
      throw Error(opt_.runDir, "holds a run with other settings (" + (diff.empty() ? std::string("config") : diff) +
                                   " differ); resume it with the same settings or use another run folder");
    }
  } else {
    store_->setMeta("config", text);
    store_->setMeta("created", std::to_string(std::time(nullptr)));
  }
}

void RunBook::addNode(const Node& n) {
  if (!nodes_.count(n.label)) nodeOrder_.push_back(n.label);
  nodes_[n.label] = n;
  store_->putNode({n.label, n.shapeId, n.source, n.generation});
}

std::string RunBook::nodeFor(int64_t shapeId, int generation) {
  for (const auto& l : nodeOrder_)
    if (nodes_.at(l).shapeId == shapeId && nodes_.at(l).root < 0) return l;
  for (const auto& l : nodeOrder_)
    if (nodes_.at(l).shapeId == shapeId) return l;
  const ShapeRecord& r = known_.at(shapeId);
  Node n;
  n.label = nodeLabel(int(nodeOrder_.size()));
  n.shapeId = shapeId;
  n.source = r.lineage.stl;
  n.generation = generation ? generation : r.lineage.generation;
  addNode(n);
  return n.label;
}

double RunBook::value(int64_t id, size_t k) const {
  auto it = known_.find(id);
  if (it == known_.end() || !it->second.ok()) return std::numeric_limits<double>::quiet_NaN();
  auto o = it->second.objectives.find(opt_.objectives[k].name);
  return o == it->second.objectives.end() ? std::numeric_limits<double>::quiet_NaN() : o->second;
}

double RunBook::score(int64_t id, size_t k) const {
  const double v = value(id, k);
  if (!std::isfinite(v)) return std::numeric_limits<double>::infinity();
  return opt_.objectives[k].maximize ? -v : v;
}

bool RunBook::hasValue(int64_t id) const { return std::isfinite(value(id, 0)); }

int64_t RunBook::bestShape(size_t k) const {
  int64_t best = 0;
  double bs = std::numeric_limits<double>::infinity();
  for (int64_t id : metOrder_) {
    const double s = score(id, k);
    if (s < bs) {
      bs = s;
      best = id;
    }
  }
  return best;
}

std::vector<ShapeRecord> RunBook::metShapes() const {
  std::vector<ShapeRecord> met;
  for (int64_t id : metOrder_) met.push_back(known_.at(id));
  return met;
}

FrameRef RunBook::submitFrame(const Lineage& l, const std::string& knownHash, const std::vector<int64_t>& near) {
  const std::string hash = knownHash.empty() ? shapeHash(readStl(l.stl)) : knownHash;
  bool inserted = false;
  ShapeRecord rec = store_->findOrInsert(hash, l, &inserted);
  const Lineage& first = rec.lineage;
  const bool cached = !(first.generation == l.generation && first.pathIndex == l.pathIndex && first.frame == l.frame &&
                        first.phase == l.phase && first.time == l.time);
  store_->addOccurrence({rec.id, l, cached});
  if (cached) ++cacheHits_;
  if (!known_.count(rec.id)) {
    metOrder_.push_back(rec.id);
    known_[rec.id] = rec;
  }
  const bool finished = rec.status == ShapeStatus::Done || (rec.status == ShapeStatus::Failed && !opt_.retryFailed);
  if (finished) {
    if (!cached && !counted_.count(rec.id)) ++reused_;
  } else if (!inflight_.count(rec.id)) {
    EvalJob job;
    job.shapeId = rec.id;
    job.stl = l.stl;
    job.workDir = (fs::path(opt_.runDir) / "evals" / std::to_string(rec.id)).string();
    job.seed = mixSeed(opt_.seed, std::stoull(hash, nullptr, 16));
    // Pending with a job id: it was running when an earlier process stopped (resetRunning); the executor
    // may still find that job (Slurm) rather than submitting it again.
    if (rec.status == ShapeStatus::Pending) job.previousJobId = rec.jobId;
    job.startFrom = startCandidates(near, rec.id);
    EvalStore* st = store_.get();
    std::atomic<int64_t>* doneCount = &doneCount_;
    inflight_[rec.id] = ex_.submit(
        job, [st](const EvalJob& j, const std::string& jobId) { st->markRunning(j.shapeId, j.workDir, jobId); },
        [st, doneCount](const EvalJob& j, const Evaluation& e) {
          st->markFinished(j.shapeId, e);
          ++*doneCount;
        });
  }
  counted_.insert(rec.id);
  return {rec.id, l.frame, l.time, l.stl, cached};
}

FrameRef RunBook::aliasFrame(const Lineage& l, int64_t shapeId) {
  store_->addOccurrence({shapeId, l, true});
  ++cacheHits_;
  return {shapeId, l.frame, l.time, l.stl, true};
}

void RunBook::waitAll(const std::function<void()>& tick) {
  for (auto& [id, f] : inflight_) {
    while (f.wait_for(std::chrono::milliseconds(250)) != std::future_status::ready) tick();
    const Evaluation e = f.get();  // rethrows an evaluator's configuration error
    ++evaluations_;
    if (auto r = store_->get(id)) known_[id] = *r;
    tick();
  }
  inflight_.clear();
}

OptimizeProgress RunBook::progress() const {
  OptimizeProgress p;
  p.done = doneCount_ + reused_;
  p.pending = int64_t(inflight_.size());
  for (const auto& [id, f] : inflight_)
    if (f.wait_for(std::chrono::seconds(0)) == std::future_status::ready) --p.pending;
  p.cacheHits = cacheHits_;
  for (size_t k = 0; k < opt_.objectives.size(); ++k) {
    const int64_t b = bestShape(k);
    if (!b) break;  // nothing done yet (every objective has its best once one shape is done)
    const Lineage& l = known_.at(b).lineage;
    p.best.push_back({opt_.objectives[k].name, value(b, k),
                      "#" + std::to_string(b) + " (g" + std::to_string(l.generation) + " " + l.path + " frame " +
                          std::to_string(l.frame) + ")"});
  }
  for (const auto& [id, r] : known_)
    if (r.status == ShapeStatus::Failed) ++p.failed;
  return p;
}

}  // namespace lm
