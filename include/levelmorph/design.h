// Design exploration: the micro-genetic algorithm of the seed (GT2018-76862, "Multiple shapes morphing",
// figures 9, 10, 13, 14, 18) over level-set morphs, with a resumable evaluation store and executors.
//
// One generation takes a ring of parents P0..Pn-1 (three in the paper: A, B, C), morphs P0->P1, P1->P2,
// ..., Pn-1->P0 (K frames each, equal pseudo-time), evaluates every frame and picks the best frame of each
// path as the next ring (D, E, F). A best frame that is a parent (frame 0 or the last) is replaced by the
// best interior frame, to avoid premature convergence. Generations repeat until the coefficient of
// variation of objective 1 over a generation's evaluated frames, std / |mean| (population std), falls
// under the threshold (2%). Then exploration: the best shape so far is put in a ring with the two shapes
// of earlier rings farthest from it in objective 1, and the micro-GA runs again to the threshold; up to 5
// times. With two objectives the non-dominated set is kept, and the first exploration morphs the best shape
// for objective 1 with the best for objective 2 (the paper's extension).
//
// See docs/DESIGN_EXPLORATION.md for the run folder, the store, resuming and the report.
#pragma once
#include <cstdint>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "levelmorph/evaluate.h"
#include "levelmorph/evaluation_json.h"  // evaluationToJson / FromJson: the result.json of a job
#include "levelmorph/evaluator_spec.h"   // ObjectiveSpec
#include "levelmorph/morph.h"
#include "levelmorph/solid.h"
#include "levelmorph/store.h"

namespace lm {

// --- executors ------------------------------------------------------------------------------------

// A shape a job may start from (a warm start): an already evaluated shape near it on its morph path.
struct StartCandidate {
  int64_t shapeId = 0;
  std::string workDir;                     // its evaluation folder (only read)
  std::shared_future<Evaluation> pending;  // valid while its evaluation is in flight; else it finished done
};

struct EvalJob {
  int64_t shapeId = 0;
  std::string stl;      // the shape
  std::string workDir;  // fresh, created by the executor
  uint64_t seed = 0;
  // The executor job of an earlier optimizer process that the store still had running for this shape (set
  // on resume). The Slurm executor waits for that job when squeue still lists it, or takes its result.json
  // when it finished with one, instead of submitting the evaluation again; otherwise it submits anew.
  std::string previousJobId = {};
  // Warm start, nearest first (the frames before it on its path, then the path's source). The executor
  // starts the job only once the candidates before the first one that finished done have all finished, and
  // gives the evaluator that one as its StartHint; none done: cold. So which solution a job starts from
  // depends only on which candidates succeeded, never on timing. Empty: cold, no waiting.
  std::vector<StartCandidate> startFrom = {};
};

// The hint `candidates` resolve to: the first that finished done (its folder), "" when none did. Sets
// *ready false (and returns "") while a candidate it would have to look at is still in flight.
std::string resolveStart(const std::vector<StartCandidate>& candidates, bool* ready);

// Runs evaluations. submit() returns at once; the future is ready when the evaluation finished. An
// evaluator's lm::Error (a configuration problem) is delivered through the future.
class Executor {
 public:
  virtual ~Executor() = default;
  virtual std::string name() const = 0;
  // Called (from any thread) when a job starts running, with an executor job id ("" for local threads).
  using StartFn = std::function<void(const EvalJob&, const std::string& jobId)>;
  // Called (from any thread) with the result, before the future becomes ready; not called when the
  // evaluator threw lm::Error (the future then holds the exception).
  using FinishFn = std::function<void(const EvalJob&, const Evaluation&)>;
  virtual std::shared_future<Evaluation> submit(const EvalJob& job, const StartFn& started,
                                                const FinishFn& finished) = 0;
};

/// @brief An executor that runs N evaluations at once on std::thread workers, calling the evaluator
/// in-process. Each job's work folder is emptied (created) before its evaluation.
/// @param evaluator  called from the workers at once: it must be thread-safe
/// @param workers    threads; at least one is started
/// @throw Error when `evaluator` is null
std::unique_ptr<Executor> makeLocalExecutor(std::shared_ptr<Evaluator> evaluator, int workers);

// Slurm: one sbatch per evaluation, polled with squeue / sacct.
struct SlurmOptions {
  std::string command;  // evaluates one shape: run as `COMMAND STL WORKDIR SEED`, writes
                        // WORKDIR/result.json (lm::Evaluation as JSON, evaluation_json.h)
  std::string partition, account, time = "01:00:00", extra;  // sbatch options ("extra": verbatim lines)
  int cpus = 1;
  std::string memory;  // e.g. "4G"
  double pollSeconds = 2;
  std::string sbatch = "sbatch", squeue = "squeue", sacct = "sacct";
  int maxQueued = 64;  // jobs in the queue at once
};

// Runs a shell command, returning its exit status and stdout (injectable for tests).
using CommandRunner = std::function<int(const std::string& command, std::string* out)>;
/// @brief Runs commands with popen (stderr joined to stdout); a signal becomes exit status 128 + signal.
CommandRunner systemCommandRunner();

/// @brief An executor that submits one sbatch job per evaluation and polls squeue / sacct for them.
/// A job that ends without WORKDIR/result.json is a failed evaluation with the tail of its log.
/// @param opt  the jobs' command and sbatch settings; at most opt.maxQueued jobs are queued at once
/// @param run  how sbatch, squeue and sacct are run
/// @throw Error when opt.command is empty
std::unique_ptr<Executor> makeSlurmExecutor(const SlurmOptions& opt, CommandRunner run = systemCommandRunner());

namespace slurm {
/// @brief The batch script for one evaluation: #SBATCH lines from `opt`, then
/// `COMMAND STL WORKDIR SEED` with the paths shell-quoted.
std::string jobScript(const SlurmOptions& opt, const EvalJob& job);
/// @brief The job id in sbatch's output: "Submitted batch job 1234" (or --parsable "1234;cluster")
/// gives "1234"; empty when there is none.
std::string parseSubmit(const std::string& sbatchOutput);
enum class JobState { Queued, Running, Completed, Failed, Unknown };
/// @brief One state per job from `squeue -h -o "%i %T" -j ...` output; a job squeue does not list is
/// absent from the map (its state is then Unknown).
std::map<std::string, JobState> parseSqueue(const std::string& out);
/// @brief One state per job from `sacct -n -P -X -o JobID,State,ExitCode -j ...` output, job steps
/// ("1234.batch") left out; COMPLETED with a non-zero exit code is Failed.
std::map<std::string, JobState> parseSacct(const std::string& out);
/// @brief A Slurm state name ("RUNNING", "CANCELLED by 0", ...) as a JobState; Unknown for others.
JobState parseState(const std::string& slurmState);
}  // namespace slurm

// --- the optimiser ---------------------------------------------------------------------------------

struct ParentSpec {
  std::string source;  // spec ("cylinder:r=0.5,h=1") or mesh file, as given; recorded in the store
  Solid solid;         // the solid it stands for, placement applied
};

// Figure 10: moving a parent changes the overlap and so the morph. Off unless rate > 0.
struct MutationOptions {
  double rate = 0;         // probability that a path's target is moved before morphing
  double translate = 0.1;  // up to this fraction of the target's largest extent, per axis
  double rotateDeg = 15;   // up to this many degrees about each axis
};

struct OptimizeOptions {
  std::string runDir;                     // created when missing; holds store.sqlite, paths/, evals/
  std::vector<ParentSpec> parents;        // the first ring (A, B, C); at least 2
  std::vector<ObjectiveSpec> objectives;  // 1 or 2; objective 1 drives selection and convergence
  MorphOptions morph;                     // lattice, K frames (default 25), engine
  double cvThreshold = 0.02;              // converged when std/|mean| of objective 1 < this
  int maxGenerations = 10;                // per phase (main run and each exploration)
  int exploreRounds = 5;                  // exploration rings after convergence (the paper: up to 5)
  uint64_t seed = 1;                      // run seed: mutations and per-evaluation seeds derive from it
  MutationOptions mutation;
  double refineDelta = 0;    // > 0: insert frames between neighbours differing by more
  int refineRounds = 1;      // how many times a path may be refined
  bool retryFailed = false;  // on resume, evaluate failed shapes again
  // Objective-1 differences below this fraction of the value are ties: a path's selection takes the first
  // of its tied frames, and the run log and report list each tie. Negative: the evaluator's measured
  // repeatability of objective 1 (Evaluator::repeatability(name); lm::measuredRepeatabilities() in
  // evaluator_spec.h lists the OpenFOAM evaluators' figures). Recorded in the
  // store (meta "tie_tolerance"); a run made before ties resumes without them.
  double tieTolerance = -1;
};

struct OptimizeProgress {
  int generation = 0;
  std::string phase;
  int64_t done = 0, pending = 0, failed = 0, cacheHits = 0;  // over the whole run
  // The best shape so far for each objective, in the run's objective order (empty until one is done):
  // a two-objective run reports both ends of its front, not only objective 1's.
  struct Best {
    std::string objective;  // "eta"
    double value = 0;
    std::string label;  // "#17 (g2 D->E frame 3)"
  };
  std::vector<Best> best;
  std::string stage;  // "morph D->E", "evaluate", ...
};
using OptimizeProgressFn = std::function<void(const OptimizeProgress&)>;

struct OptimizeResult {
  std::vector<GenerationRecord> generations;
  int64_t bestId = 0;
  double best = 0;
  std::vector<int64_t> pareto;  // non-dominated shape ids (two objectives), sorted
  int64_t evaluations = 0;      // evaluations run by this call
  int64_t cacheHits = 0;        // frame occurrences served from the store in this call
  int64_t reused = 0;           // finished evaluations found from an earlier (interrupted) call
  int resetRunning = 0;         // rows left running by a dead process, re-run
  std::string stopReason;
  double tieTolerance = 0;            // the one the run used
  std::vector<std::string> ties;      // each selection decided among ties, in run order
  std::vector<int64_t> tiedWithBest;  // shapes within the tie tolerance of the best
};

/// @brief Runs (or resumes) the optimisation in opt.runDir: the micro-GA from the parents' ring to
/// convergence, then the exploration rings. Deterministic: a resumed run replays the same decisions and
/// evaluates only what the store lacks.
/// @param opt        the run; opt.runDir is created when missing and holds one run (RunConfig)
/// @param evaluator  its objective names must include opt.objectives; only its name() and
///                   objectiveNames() are used here, the executor evaluates
/// @param executor   where the evaluations run (makeLocalExecutor, makeSlurmExecutor)
/// @param progress   called from this thread as the run goes on
/// @throw Error for a bad configuration (naming the field: "frames", "run_dir", "objectives", ...), when
/// another optimiser holds runDir, when runDir holds a run with other settings, or an evaluator's
/// configuration error
OptimizeResult optimize(const OptimizeOptions& opt, Evaluator& evaluator, Executor& executor,
                        const OptimizeProgressFn& progress = {});

/// @brief The non-dominated shapes among `shapes` by id, ascending: done shapes with a finite value of
/// every objective in `obj`, each minimised or maximised as it says.
std::vector<int64_t> paretoFront(const std::vector<ShapeRecord>& shapes, const std::vector<ObjectiveSpec>& obj);

/// @brief The label of node `index` of a run: 0 -> "A", 25 -> "Z", 26 -> "AA", 27 -> "AB".
std::string nodeLabel(int index);

}  // namespace lm
