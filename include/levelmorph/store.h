// The evaluation store of a design run: one SQLite database (RUN/store.sqlite) that makes an optimisation
// resumable and never evaluates the same shape twice.
//
//   shapes       one row per distinct shape (canonical hash of its quantised surface): status
//                (pending, running, done, failed + reason), objectives (JSON), timings, files, the
//                lineage of the frame that first produced it (generation, path "A->B", frame, parents,
//                mutation), and the solution a warm start began from (started_from; added later: older
//                stores get the column, empty, when opened).
//   occurrences  one row per frame of a morph path that produced a shape (a shape met again is a
//                cache hit: served from `shapes`, never evaluated again).
//   paths        one row per morph path (source, target, mutation, frame times, folder).
//   generations  one row per finished generation (ring, statistics, selected shapes).
//   meta         key/value: configuration of the run, parent specs.
//
// Paths of the run's own files are stored relative to the run folder (RunPaths), and the records come
// back with absolute paths under wherever the folder is now.
//
// The database uses WAL journaling and one transaction per change, so a process killed at any point
// leaves a consistent store; rows left "running" by a dead process are reset to "pending" on resume.
// All methods are thread-safe (one connection behind a mutex).
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "levelmorph/evaluate.h"
#include "levelmorph/shape_hash.h"
#include "levelmorph/trimesh.h"

struct sqlite3;

namespace lm {

enum class ShapeStatus { Pending, Running, Done, Failed };
/// @brief "pending", "running", "done", "failed": the status as the store spells it.
const char* shapeStatusName(ShapeStatus s);
/// @brief The inverse of shapeStatusName; Pending for any other text.
ShapeStatus parseShapeStatus(const std::string& s);

/// @brief Mixes two 64-bit values (splitmix64's finaliser): per-evaluation seeds from the run seed and a
/// shape's hash, the same on every platform. Shapes are keyed by shapeHash (shape_hash.h).
uint64_t mixSeed(uint64_t a, uint64_t b);

// Where a frame came from.
struct Lineage {
  int generation = 0;
  std::string phase;             // "ga", "explore-1", ...
  std::string path;              // "A->B"
  int pathIndex = 0;             // position of the path in its generation
  int frame = 0;                 // index on the (possibly refined) path
  double time = 0;               // pseudo-time of the frame
  std::string parentA, parentB;  // the path's source and target node labels ("A", "D"; see NodeRecord)
  std::string mutation;          // placement applied before the morph, empty when none
  std::string stl;               // the frame's STL
};

struct ShapeRecord {
  int64_t id = 0;
  std::string hash;
  ShapeStatus status = ShapeStatus::Pending;
  std::string reason;
  std::map<std::string, double> objectives;
  std::map<std::string, double> diagnostics;
  std::string note;
  double seconds = 0;  // evaluation wall time
  std::string workDir;
  std::string jobId;  // executor job (Slurm job id)
  int attempts = 0;
  double created = 0, started = 0, finished = 0;  // unix seconds
  Lineage lineage;                                // of the first occurrence
  std::string startedFrom;                        // warm start: the solution the evaluation started from (empty: cold)
  bool ok() const { return status == ShapeStatus::Done; }
};

struct Occurrence {
  int64_t shapeId = 0;
  Lineage lineage;
  bool cached = false;  // the shape was already in the store when this frame met it
};

struct PathRecord {
  int generation = 0;
  std::string phase, label, source, target, mutation, dir;
  std::string note;  // why the path gave no frames (a failed morph), or what was rejected
  int pathIndex = 0;
  int refinements = 0;
  std::vector<double> times;
};

// A shape that took part in a ring: a root parent (shapeId 0, source = its spec or file) or a selected
// frame (source = its STL). Labels run A, B, C, D, ... Z, AA, AB, ...
struct NodeRecord {
  std::string label;
  int64_t shapeId = 0;
  std::string source;
  int generation = 0;  // 0 for the roots, else the generation whose path produced it
};

struct GenerationRecord {
  int generation = 0;
  std::string phase;
  std::vector<std::string> ring;  // member node labels
  int frames = 0;                 // frame occurrences in the generation
  int evaluated = 0;              // with a value
  int newShapes = 0;              // shapes first met in this generation
  int cacheHits = 0;              // occurrences served from the store
  int failed = 0;
  double best = 0, mean = 0, variance = 0, cv = 0;  // of objective 1 over the evaluated frames
  int64_t bestId = 0;
  std::vector<std::string> selected;  // node labels chosen from this generation's paths
  bool converged = false;             // cv under the threshold
};

// How the store writes the paths of the run's files: relative to the run folder (the store's folder)
// when inside it, so a moved or copied run folder finds its own files; absolute otherwise. Reading
// resolves relative text against the store's current folder and keeps absolute text (older stores).
class RunPaths {
 public:
  /// @param storePath  the store's file; its folder is the run folder
  explicit RunPaths(const std::string& storePath);
  /// @brief The text stored for `path`: relative to the run folder when inside it, else absolute.
  std::string store(const std::string& path) const;
  /// @brief The path stored as `text`: relative text under the run folder as it is now, absolute as is.
  std::string resolve(const std::string& text) const;

 private:
  std::filesystem::path root_;
};

class EvalStore {
 public:
  /// @brief Opens the database at `path`, creating it and its tables when missing.
  /// @throw Error(path, ...) when it cannot be opened or is not a store
  explicit EvalStore(const std::string& path);
  ~EvalStore();
  EvalStore(const EvalStore&) = delete;
  EvalStore& operator=(const EvalStore&) = delete;

  const std::string& path() const { return path_; }

  // Every method throws lm::Error("store", "SQL error: ...") when SQLite fails.

  /// @brief The shape with `hash`, inserted as pending with `lineage` when the store lacks it.
  /// @param inserted  when given, set to whether it was inserted
  ShapeRecord findOrInsert(const std::string& hash, const Lineage& lineage, bool* inserted);
  /// @brief The shape with `hash`, if any.
  std::optional<ShapeRecord> find(const std::string& hash) const;
  /// @brief The shape with store id `id`, if any.
  std::optional<ShapeRecord> get(int64_t id) const;
  /// @brief Every shape, by id.
  std::vector<ShapeRecord> shapes() const;

  /// @brief Marks a shape running in `workDir`, one attempt more unless `jobId` is the executor job it
  /// already had (a resumed run waiting for the same Slurm job).
  void markRunning(int64_t id, const std::string& workDir, const std::string& jobId = "");
  /// @brief Records a finished evaluation: done with its objectives, or failed with its reason.
  void markFinished(int64_t id, const Evaluation& e);
  /// @brief Rows left "running" (by a dead process) become pending again.
  /// @return how many
  int resetRunning();

  /// @brief Records a frame occurrence; a second call for the same (generation, path index, frame, time)
  /// is ignored.
  void addOccurrence(const Occurrence& o);
  /// @brief Every occurrence, by generation, path index, time and frame.
  std::vector<Occurrence> occurrences() const;

  /// @brief Records a path, replacing the one with its (generation, label).
  void putPath(const PathRecord& p);
  /// @brief Every path, by generation and path index.
  std::vector<PathRecord> paths() const;
  /// @brief Records a node, replacing the one with its label.
  void putNode(const NodeRecord& n);
  /// @brief Every node, by generation, then label (A..Z before AA).
  std::vector<NodeRecord> nodes() const;
  /// @brief Records a finished generation, replacing the one with its number.
  void putGeneration(const GenerationRecord& g);
  /// @brief Every generation, by number.
  std::vector<GenerationRecord> generations() const;

  /// @brief Sets meta `key` (e.g. "config": the run's RunConfig as JSON).
  void setMeta(const std::string& key, const std::string& value);
  /// @brief Meta `key`, if set.
  std::optional<std::string> meta(const std::string& key) const;

  /// @brief Writes one line per shape: id, hash, status, reason, each objective, seconds, lineage, files.
  /// @throw Error when the file cannot be written (it is written atomically)
  void exportCsv(const std::string& csvPath) const;

 private:
  void exec(const char* sql) const;
  bool hasColumn(const char* table, const char* column) const;
  std::string path_;
  RunPaths paths_;
  sqlite3* db_ = nullptr;
  mutable std::mutex mu_;
};

}  // namespace lm
