// The micro-GA (see include/levelmorph/design.h and docs/DESIGN_EXPLORATION.md).
//
// Determinism and resuming: the algorithm is replayed from the start on every call. Morph outputs are
// deterministic (and a finished path folder is reused), so every frame gets the same canonical hash and
// the store answers it: finished shapes are served, unfinished ones evaluated. Every decision (selection,
// statistics, exploration partners) uses only the shapes met so far in this replay, in a fixed order,
// never the store's contents as a whole or the order in which evaluations completed.
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "levelmorph/design.h"
#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/morph_run.h"

namespace lm {

namespace fs = std::filesystem;
using nlohmann::json;

std::string nodeLabel(int index) {
  std::string s;
  int n = index;
  do {
    s.insert(s.begin(), char('A' + n % 26));
    n = n / 26 - 1;
  } while (n >= 0);
  return s;
}

std::vector<int64_t> paretoFront(const std::vector<ShapeRecord>& shapes, const std::vector<ObjectiveSpec>& obj) {
  std::vector<std::pair<int64_t, std::vector<double>>> pts;
  for (const auto& r : shapes) {
    if (!r.ok()) continue;
    std::vector<double> v;
    for (const auto& o : obj) {
      auto it = r.objectives.find(o.name);
      if (it == r.objectives.end() || !std::isfinite(it->second)) break;
      v.push_back(o.maximize ? -it->second : it->second);  // minimise all
    }
    if (v.size() == obj.size()) pts.push_back({r.id, v});
  }
  std::vector<int64_t> front;
  for (size_t i = 0; i < pts.size(); ++i) {
    bool dominated = false;
    for (size_t j = 0; j < pts.size() && !dominated; ++j) {
      if (i == j) continue;
      bool le = true, lt = false;
      for (size_t k = 0; k < obj.size(); ++k) {
        le = le && pts[j].second[k] <= pts[i].second[k];
        lt = lt || pts[j].second[k] < pts[i].second[k];
      }
      dominated = le && lt;
    }
    if (!dominated) front.push_back(pts[i].first);
  }
  std::sort(front.begin(), front.end());
  return front;
}

namespace {

uint64_t hashText(const std::string& s) { return fnv1a64(s.data(), s.size()); }

// Uniform in [0, 1) from a 64-bit generator, identical on every platform.
struct Rng {
  uint64_t state;
  uint64_t next() {
    state += 0x9e3779b97f4a7c15ull;
    return mixSeed(state, 0);
  }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
  double symmetric() { return 2 * uniform() - 1; }
};

// The run folder's lock: one optimiser per folder. Released by the kernel when the process dies.
class RunLock {
 public:
  explicit RunLock(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT, 0644);
    if (fd_ < 0) throw Error(path, "cannot create the run lock");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      throw Error(fs::path(path).parent_path().string(), "another levelmorph optimize is running in this folder");
    }
  }
  ~RunLock() {
    ::flock(fd_, LOCK_UN);
    ::close(fd_);
  }

 private:
  int fd_ = -1;
};

struct Node {
  std::string label;
  int64_t shapeId = 0;   // the shape it stands for (roots: their first frame once morphed)
  std::string source;    // roots: spec/file; frames: the STL
  int root = -1;         // index into opt.parents for roots
  int generation = 0;
};

// A frame of a morph path: its index and time in the path's folder, and its canonical hash where the
// morph has just run (empty for a folder finished by an earlier run).
struct PathFrame {
  int index = 0;
  double time = 0;
  std::string hash;
};

struct FrameRef {
  int64_t shapeId = 0;
  int frame = 0;
  double time = 0;
  std::string stl;
  bool cached = false;
};

struct PathRun {
  int index = 0;
  std::string label, source, target, dir, mutation, note;
  std::vector<FrameRef> frames;  // sorted by time
  std::vector<double> times;
  int refinements = 0;
};


class Optimizer {
 public:
  Optimizer(const OptimizeOptions& opt, Evaluator& ev, Executor& ex, const OptimizeProgressFn& progress)
      : opt_(opt), ev_(ev), ex_(ex), progress_(progress) {
    // Absolute, so stored file paths and remote (Slurm) jobs do not depend on the working directory.
    if (!opt_.runDir.empty()) opt_.runDir = fs::absolute(opt_.runDir).lexically_normal().string();
  }

  OptimizeResult run() {
    validate();
    std::error_code ec;
    fs::create_directories(fs::path(opt_.runDir) / "paths", ec);
    fs::create_directories(fs::path(opt_.runDir) / "evals", ec);
    if (ec) throw Error(opt_.runDir, "cannot create the run folder: " + ec.message());
    RunLock lock((fs::path(opt_.runDir) / "lock").string());
    store_ = std::make_unique<EvalStore>((fs::path(opt_.runDir) / "store.sqlite").string());
    checkConfig();
    res_.resetRunning = store_->resetRunning();

    std::vector<std::string> ring;
    for (size_t i = 0; i < opt_.parents.size(); ++i) {
      Node n;
      n.label = nodeLabel(int(i));
      n.source = opt_.parents[i].source;
      n.root = int(i);
      addNode(n);
      ring.push_back(n.label);
    }

    bool converged = runPhase("ga", ring);
    res_.stopReason = converged ? "converged" : "generation limit";
    // Exploration (step 4): the best shape with shapes of earlier rings.
    std::set<std::string> usedPartners;
    int rounds = 0;
    for (int r = 1; r <= opt_.exploreRounds; ++r) {
      const int64_t best = bestShape(0);
      if (!best) break;
      const std::string x = nodeFor(best);
      std::vector<std::string> xring{x};
      if (r == 1 && opt_.objectives.size() == 2) {
        const int64_t best2 = bestShape(1);
        if (best2 && best2 != best) xring.push_back(nodeFor(best2));
      }
      if (xring.size() == 1) {
        const double vx = value(best, 0);
        std::vector<std::pair<double, std::string>> pool;
        for (const auto& label : nodeOrder_) {
          const Node& n = nodes_.at(label);
          if (label == x || n.shapeId == best || usedPartners.count(label) || !n.shapeId) continue;
          const double v = value(n.shapeId, 0);
          if (!std::isfinite(v)) continue;
          pool.push_back({-std::fabs(v - vx), label});  // farthest first, then label order (stable)
        }
        std::stable_sort(pool.begin(), pool.end(),
                         [](const auto& a, const auto& b) { return a.first < b.first; });
        for (size_t k = 0; k < pool.size() && xring.size() < 3; ++k) xring.push_back(pool[k].second);
      }
      if (xring.size() < 2) break;
      for (size_t k = 1; k < xring.size(); ++k) usedPartners.insert(xring[k]);
      runPhase("explore-" + std::to_string(r), xring);
      ++rounds;
    }
    if (rounds) res_.stopReason += ", " + std::to_string(rounds) + " exploration round" + (rounds > 1 ? "s" : "");

    res_.generations = store_->generations();
    res_.bestId = bestShape(0);
    res_.best = res_.bestId ? value(res_.bestId, 0) : 0;
    if (opt_.objectives.size() == 2) {
      std::vector<ShapeRecord> met;
      for (int64_t id : metOrder_) met.push_back(known_.at(id));
      res_.pareto = paretoFront(met, opt_.objectives);
    }
    report("done");
    return res_;
  }

 private:
  // --- setup ---
  void validate() {
    if (opt_.runDir.empty()) throw Error("run_dir", "no run folder given");
    if (opt_.parents.size() < 2) throw Error("parents", "need at least two parent shapes (the paper uses three)");
    if (opt_.objectives.empty() || opt_.objectives.size() > 2) throw Error("objectives", "give one or two objectives");
    const auto names = ev_.objectiveNames();
    for (const auto& o : opt_.objectives)
      if (std::find(names.begin(), names.end(), o.name) == names.end()) {
        std::string list;
        for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
        throw Error("objectives", "'" + o.name + "' is not an objective of " + ev_.name() + " (it gives " + list + ")");
      }
    if (!(opt_.cvThreshold > 0)) throw Error("threshold", "must be positive");
    if (opt_.morph.frames < 3 && opt_.morph.frameTimes.empty())
      throw Error("frames", "need at least 3 frames per path (an interior frame to select)");
    if (opt_.maxGenerations < 1) throw Error("max_generations", "must be at least 1");
  }

  void checkConfig() {
    json c;
    for (const auto& p : opt_.parents) c["parents"].push_back(p.source);
    for (const auto& o : opt_.objectives) c["objectives"].push_back({o.name, o.maximize ? "max" : "min"});
    c["evaluator"] = ev_.name();
    const MorphOptions& m = opt_.morph;
    c["morph"] = {{"frames", m.frames},
                  {"resolution", m.lattice.resolution},
                  {"voxel", m.lattice.voxel},
                  {"band", m.lattice.bandwidth},
                  {"engine", m.engine == MorphEngine::Arrival ? "arrival" : "pde"},
                  {"spacing", m.spacing == FrameSpacing::Time ? "time" : "volume"},
                  {"tolerance", m.tolerance}};
    c["threshold"] = opt_.cvThreshold;
    c["max_generations"] = opt_.maxGenerations;
    c["explore"] = opt_.exploreRounds;
    c["seed"] = std::to_string(opt_.seed);
    c["mutation"] = {opt_.mutation.rate, opt_.mutation.translate, opt_.mutation.rotateDeg};
    c["refine"] = {opt_.refineDelta, opt_.refineRounds};
    const std::string text = c.dump();
    if (auto old = store_->meta("config")) {
      if (*old != text) {
        json o = json::parse(*old, nullptr, false);
        std::string diff;
        if (o.is_object())
          for (auto it = c.begin(); it != c.end(); ++it)
            if (!o.contains(it.key()) || o[it.key()] != *it) diff += (diff.empty() ? "" : ", ") + it.key();
        throw Error(opt_.runDir, "holds a run with other settings (" + (diff.empty() ? std::string("config") : diff) +
                                     " differ); resume it with the same settings or use another -o");
      }
    } else {
      store_->setMeta("config", text);
      store_->setMeta("created", std::to_string(std::time(nullptr)));
    }
  }

  // --- nodes ---
  void addNode(const Node& n) {
    if (!nodes_.count(n.label)) nodeOrder_.push_back(n.label);
    nodes_[n.label] = n;
    store_->putNode({n.label, n.shapeId, n.source, n.generation});
  }

  // The node standing for a shape, created when the shape has none yet.
  std::string nodeFor(int64_t shapeId, int generation = 0) {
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

  Solid solidOf(const Node& n) {
    if (n.root >= 0) return opt_.parents[size_t(n.root)].solid;
    return Solid::mesh(readStl(n.source), n.label);
  }

  // --- values ---
  double score(int64_t id, size_t k) const {
    const double v = value(id, k);
    if (!std::isfinite(v)) return std::numeric_limits<double>::infinity();
    return opt_.objectives[k].maximize ? -v : v;
  }
  double value(int64_t id, size_t k) const {
    auto it = known_.find(id);
    if (it == known_.end() || !it->second.ok()) return std::numeric_limits<double>::quiet_NaN();
    auto o = it->second.objectives.find(opt_.objectives[k].name);
    return o == it->second.objectives.end() ? std::numeric_limits<double>::quiet_NaN() : o->second;
  }
  bool hasValue(int64_t id) const { return std::isfinite(value(id, 0)); }

  // Best shape met so far for objective k (ties: first met).
  int64_t bestShape(size_t k) const {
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

  // --- evaluation ---
  // `knownHash`: the frame's hash when its morph has just run (from memory); empty: read from its STL.
  FrameRef submitFrame(const Lineage& l, const std::string& knownHash) {
    const std::string hash = knownHash.empty() ? shapeHash(readStl(l.stl)) : knownHash;
    bool inserted = false;
    ShapeRecord rec = store_->findOrInsert(hash, l, &inserted);
    const Lineage& first = rec.lineage;
    const bool cached = !(first.generation == l.generation && first.pathIndex == l.pathIndex && first.frame == l.frame &&
                          first.phase == l.phase && first.time == l.time);
    store_->addOccurrence({rec.id, l, cached});
    if (cached) {
      ++res_.cacheHits;
      ++cacheHits_;
    }
    if (!known_.count(rec.id)) {
      metOrder_.push_back(rec.id);
      known_[rec.id] = rec;
    }
    const bool finished = rec.status == ShapeStatus::Done || (rec.status == ShapeStatus::Failed && !opt_.retryFailed);
    if (finished) {
      if (!cached && !counted_.count(rec.id)) ++res_.reused;
    } else if (!inflight_.count(rec.id)) {
      EvalJob job;
      job.shapeId = rec.id;
      job.stl = l.stl;
      job.workDir = (fs::path(opt_.runDir) / "evals" / std::to_string(rec.id)).string();
      job.seed = mixSeed(opt_.seed, std::stoull(hash, nullptr, 16));
      // Pending with a job id: it was running when an earlier process stopped (resetRunning); the executor
      // may still find that job (Slurm) rather than submitting it again.
      if (rec.status == ShapeStatus::Pending) job.previousJobId = rec.jobId;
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

  // A frame that is an already known shape: recorded as an occurrence served from the store.
  FrameRef aliasFrame(const Lineage& l, int64_t shapeId) {
    store_->addOccurrence({shapeId, l, true});
    ++res_.cacheHits;
    ++cacheHits_;
    return {shapeId, l.frame, l.time, l.stl, true};
  }

  void waitAll() {
    for (auto& [id, f] : inflight_) {
      while (f.wait_for(std::chrono::milliseconds(250)) != std::future_status::ready) report("evaluate");
      const Evaluation e = f.get();  // rethrows an evaluator's configuration error
      ++res_.evaluations;
      if (auto r = store_->get(id)) known_[id] = *r;
      report("evaluate");
    }
    inflight_.clear();
  }

  // --- morph paths ---
  PathRun morphPath(int gen, const std::string& phase, int index, const std::string& srcLabel,
                    const std::string& dstLabel) {
    PathRun p;
    p.index = index;
    p.source = srcLabel;
    p.target = dstLabel;
    p.label = srcLabel + "->" + dstLabel;
    char dirName[128];
    std::snprintf(dirName, sizeof dirName, "g%02d_p%d_%s-%s", gen, index, srcLabel.c_str(), dstLabel.c_str());
    p.dir = (fs::path(opt_.runDir) / "paths" / dirName).string();
    const Node& src = nodes_.at(srcLabel);
    const Node& dst = nodes_.at(dstLabel);
    Solid a = solidOf(src), b = solidOf(dst);

    // Mutation (figure 10): move the target before morphing, seeded by the run seed and the path.
    Solid bm = mutatedTarget(gen, phase, index, b, &p.mutation);
    report("morph " + p.label);
    MorphOptions mo = opt_.morph;
    std::vector<PathFrame> frames;
    bool converged = false;
    try {
      frames = morphFrames(a, bm, mo, p.dir, srcLabel, dstLabel, &converged);
    } catch (const Error& e) {
      if (p.mutation.empty()) {
        p.note = "morph failed: " + e.problem();
      } else {
        p.note = "mutation rejected (" + e.problem() + "); morphed without it";
        p.mutation.clear();
        try {
          frames = morphFrames(a, b, mo, p.dir, srcLabel, dstLabel, &converged);
        } catch (const Error& e2) {
          p.note = "morph failed: " + e2.problem();
        }
      }
    }
    for (const PathFrame& f : frames) {
      const int fi = f.index;
      const double t = f.time;
      Lineage l;
      l.generation = gen;
      l.phase = phase;
      l.path = p.label;
      l.pathIndex = index;
      l.frame = fi;
      l.time = t;
      l.parentA = srcLabel;
      l.parentB = dstLabel;
      l.mutation = p.mutation;
      l.stl = MorphOutput{.dir = p.dir}.framePath(fi);
      // Frame 0 is the source put back on the lattice, and the last frame of a converged morph to an
      // unmoved target is the target to within the tolerance: a shape already evaluated stands for each
      // (re-meshing the same shape only adds mesh noise, and a "new best" that is a parent's copy).
      const bool last = fi == frames.back().index && converged && p.mutation.empty();
      const int64_t same = fi == 0 ? src.shapeId : (last ? dst.shapeId : 0);
      p.frames.push_back(same && known_.count(same) ? aliasFrame(l, same) : submitFrame(l, f.hash));
      p.times.push_back(t);
      report("morph " + p.label);
    }
    // Roots stand for their first rasterised frame (its value is the parent's).
    if (src.root >= 0 && !src.shapeId && !p.frames.empty()) {
      Node n = src;
      n.shapeId = p.frames.front().shapeId;
      addNode(n);
    }
    store_->putPath(pathRecord(gen, phase, p));
    return p;
  }

  PathRecord pathRecord(int gen, const std::string& phase, const PathRun& p) const {
    PathRecord r;
    r.generation = gen;
    r.phase = phase;
    r.label = p.label;
    r.pathIndex = p.index;
    r.source = p.source;
    r.target = p.target;
    r.mutation = p.mutation;
    r.dir = p.dir;
    r.refinements = p.refinements;
    r.times = p.times;
    r.note = p.note;
    return r;
  }

  // Morphs into `dir` unless a finished folder is there (morphs are deterministic), and lists the frames:
  // those just morphed with their hashes from memory, those of a finished folder from its summary (their
  // hashes are then read from the STLs when submitted).
  std::vector<PathFrame> morphFrames(const Solid& a, const Solid& b, const MorphOptions& mo, const std::string& dir,
                                     const std::string& an, const std::string& bn, bool* converged) {
    MorphOutput out;
    out.dir = dir;
    out.vtp = false;
    out.keepMeshes = false;  // the hashes are all the optimiser takes from memory
    out.sourceName = an;
    out.targetName = bn;
    std::vector<PathFrame> v;
    if (fs::exists(out.summaryPath())) {
      const MorphResult r = readMorphSummary(dir);
      for (const FrameRecord& f : r.frames) v.push_back({f.index, f.time, ""});
      *converged = r.converged;
      return v;
    }
    std::vector<FrameShape> shapes;
    const MorphResult r = morphToFolder(a, b, mo, out, {}, &shapes);
    for (size_t i = 0; i < r.frames.size(); ++i) v.push_back({r.frames[i].index, r.frames[i].time, shapes[i].hash});
    *converged = r.converged;
    return v;
  }

  // Adaptive increments: frames between neighbours whose objective differs by more than refineDelta.
  void refine(int gen, const std::string& phase, PathRun& p) {
    const Node& src = nodes_.at(p.source);
    const Node& dst = nodes_.at(p.target);
    for (int round = 1; round <= opt_.refineRounds; ++round) {
      std::vector<double> extra;
      for (size_t i = 0; i + 1 < p.frames.size(); ++i) {
        const double v0 = value(p.frames[i].shapeId, 0), v1 = value(p.frames[i + 1].shapeId, 0);
        if (std::isfinite(v0) && std::isfinite(v1) && std::fabs(v1 - v0) > opt_.refineDelta)
          extra.push_back(0.5 * (p.frames[i].time + p.frames[i + 1].time));
      }
      if (extra.empty() || !p.note.empty()) return;
      std::vector<double> times = p.times;
      times.insert(times.end(), extra.begin(), extra.end());
      std::sort(times.begin(), times.end());
      MorphOptions mo = opt_.morph;
      mo.frameTimes = times;
      Solid a = solidOf(src), b = solidOf(dst);
      const std::string dir = p.dir + "_r" + std::to_string(round);
      report("refine " + p.label);
      std::vector<PathFrame> frames;
      try {
        std::string m;
        const Solid bm = p.mutation.empty() ? b : mutatedTarget(gen, phase, p.index, b, &m);
        bool converged = false;  // only fresh interior frames are taken from a refinement
        frames = morphFrames(a, bm, mo, dir, p.source, p.target, &converged);
      } catch (const Error& e) {
        p.note = "refinement failed: " + e.problem();
        break;
      }
      const std::set<double> fresh(extra.begin(), extra.end());
      for (const PathFrame& f : frames) {
        const int fi = f.index;
        const double t = f.time;
        if (!fresh.count(t)) continue;
        Lineage l;
        l.generation = gen;
        l.phase = phase;
        l.path = p.label;
        l.pathIndex = p.index;
        l.frame = fi;
        l.time = t;
        l.parentA = p.source;
        l.parentB = p.target;
        l.mutation = p.mutation;
        l.stl = MorphOutput{.dir = dir}.framePath(fi);
        p.frames.push_back(submitFrame(l, f.hash));
        p.times.push_back(t);
      }
      std::sort(p.frames.begin(), p.frames.end(), [](const FrameRef& x, const FrameRef& y) { return x.time < y.time; });
      std::sort(p.times.begin(), p.times.end());
      p.refinements = round;
      waitAll();
      store_->putPath(pathRecord(gen, phase, p));
    }
  }

  // The path's target, moved when the path's draw (seeded by run seed, phase, generation and path index)
  // falls under the mutation rate; `desc` says how. The same path always draws the same mutation.
  Solid mutatedTarget(int gen, const std::string& phase, int index, const Solid& b, std::string* desc) {
    if (!(opt_.mutation.rate > 0)) return b;
    Rng rng{mixSeed(opt_.seed, hashText(phase + "/" + std::to_string(gen) + "/" + std::to_string(index)))};
    if (!(rng.uniform() < opt_.mutation.rate)) return b;
    const BBox bb = b.bounds();
    const double ext = bb.maxExtent(), tr = opt_.mutation.translate * ext, rd = opt_.mutation.rotateDeg;
    const Vec3 t{rng.symmetric() * tr, rng.symmetric() * tr, rng.symmetric() * tr};
    const Vec3 rot{rng.symmetric() * rd, rng.symmetric() * rd, rng.symmetric() * rd};
    const Vec3 c = bb.center();
    char m[200];
    std::snprintf(m, sizeof m, "target moved %.4g,%.4g,%.4g rotated %.3g,%.3g,%.3g deg about its centre", t.x, t.y, t.z,
                  rot.x, rot.y, rot.z);
    if (desc) *desc = m;
    return b.transformed(
        Similarity::translation(-c).then(Similarity::rotationDeg(rot)).then(Similarity::translation(c + t)));
  }

  // --- generations ---
  // Runs micro-GA generations from `ring` until converged (true) or the generation limit (false).
  bool runPhase(const std::string& phase, std::vector<std::string> ring) {
    for (int g = 0; g < opt_.maxGenerations; ++g) {
      const int gen = ++generation_;
      phase_ = phase;
      const int64_t hitsBefore = cacheHits_;
      std::vector<PathRun> paths;
      // Pipelined: a path's frames are evaluated by the executor while the next path is morphed.
      for (size_t i = 0; i < ring.size(); ++i)
        paths.push_back(morphPath(gen, phase, int(i), ring[i], ring[(i + 1) % ring.size()]));
      waitAll();
      if (opt_.refineDelta > 0)
        for (auto& p : paths) refine(gen, phase, p);

      GenerationRecord rec;
      rec.generation = gen;
      rec.phase = phase;
      rec.ring = ring;
      std::vector<double> vals;
      std::set<int64_t> fresh;
      double bestScore = std::numeric_limits<double>::infinity();
      for (const auto& p : paths)
        for (const auto& f : p.frames) {
          ++rec.frames;
          if (!f.cached) ++rec.newShapes;
          if (hasValue(f.shapeId)) {
            vals.push_back(value(f.shapeId, 0));
            if (score(f.shapeId, 0) < bestScore) {
              bestScore = score(f.shapeId, 0);
              rec.bestId = f.shapeId;
            }
          } else {
            ++rec.failed;
          }
        }
      rec.cacheHits = int(cacheHits_ - hitsBefore);
      rec.evaluated = int(vals.size());
      if (!vals.empty()) {
        double s = 0;
        for (double v : vals) s += v;
        rec.mean = s / double(vals.size());
        double q = 0;
        for (double v : vals) q += (v - rec.mean) * (v - rec.mean);
        rec.variance = q / double(vals.size());
        const double sd = std::sqrt(rec.variance);
        rec.cv = rec.mean != 0 ? sd / std::fabs(rec.mean) : (sd == 0 ? 0 : std::numeric_limits<double>::infinity());
        rec.best = value(rec.bestId, 0);
        rec.converged = rec.cv < opt_.cvThreshold;
      } else {
        rec.cv = std::numeric_limits<double>::infinity();
      }

      // Selection: the best interior frame of each path (a best endpoint is a parent: premature convergence).
      std::vector<std::string> next;
      for (const auto& p : paths) {
        int64_t pick = 0;
        double ps = std::numeric_limits<double>::infinity();
        for (size_t i = 1; i + 1 < p.frames.size(); ++i)
          if (score(p.frames[i].shapeId, 0) < ps) {
            ps = score(p.frames[i].shapeId, 0);
            pick = p.frames[i].shapeId;
          }
        if (!pick)  // no interior frame has a value: the best endpoint, else keep the source
          for (const auto& f : p.frames)
            if (score(f.shapeId, 0) < ps) {
              ps = score(f.shapeId, 0);
              pick = f.shapeId;
            }
        next.push_back(pick ? nodeFor(pick, gen) : p.source);
      }
      rec.selected = next;
      store_->putGeneration(rec);
      report("generation " + std::to_string(gen) + " done");
      if (rec.converged) return true;
      ring = next;
    }
    return false;
  }

  void report(const std::string& stage) {
    if (!progress_) return;
    OptimizeProgress p;
    p.generation = generation_;
    p.phase = phase_;
    p.done = doneCount_ + res_.reused;
    p.pending = int64_t(inflight_.size());
    for (const auto& [id, f] : inflight_)
      if (f.wait_for(std::chrono::seconds(0)) == std::future_status::ready) --p.pending;
    p.cacheHits = cacheHits_;
    p.stage = stage;
    if (int64_t b = bestShape(0)) {
      p.best = value(b, 0);
      const Lineage& l = known_.at(b).lineage;
      p.bestLabel = "#" + std::to_string(b) + " (g" + std::to_string(l.generation) + " " + l.path + " frame " +
                    std::to_string(l.frame) + ")";
    }
    for (const auto& [id, r] : known_)
      if (r.status == ShapeStatus::Failed) ++p.failed;
    progress_(p);
  }

  OptimizeOptions opt_;
  Evaluator& ev_;
  Executor& ex_;
  OptimizeProgressFn progress_;
  std::unique_ptr<EvalStore> store_;
  OptimizeResult res_;
  std::map<std::string, Node> nodes_;
  std::vector<std::string> nodeOrder_;
  std::map<int64_t, ShapeRecord> known_;
  std::vector<int64_t> metOrder_;
  std::set<int64_t> counted_;
  std::map<int64_t, std::shared_future<Evaluation>> inflight_;
  std::atomic<int64_t> doneCount_{0};
  int64_t cacheHits_ = 0;
  int generation_ = 0;
  std::string phase_ = "ga";
};

}  // namespace

OptimizeResult optimize(const OptimizeOptions& opt, Evaluator& evaluator, Executor& executor,
                        const OptimizeProgressFn& progress) {
  Optimizer o(opt, evaluator, executor, progress);
  return o.run();
}

}  // namespace lm
