// levelmorph optimize A B C -o RUN ...: the micro-GA of the seed over morphs of the parents, resumable.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include "cli_common.h"
#include "levelmorph/atomic_file.h"
#include "levelmorph/design.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluation_json.h"
#include "levelmorph/evaluator_spec.h"
#include "levelmorph/report.h"
#include "levelmorph/store.h"

namespace lm::cli {

namespace {

namespace fs = std::filesystem;

std::string quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

std::string selfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("levelmorph") : p.string();
}

// The spec file a Slurm job reads (`--eval-spec`): the run's evaluator, with the reference made absolute
// because the job runs in its own work folder.
std::string writeJobSpec(EvaluatorSpec spec, const std::string& runDir) {
  if (!spec.geometric.reference.empty()) spec.geometric.reference = fs::absolute(spec.geometric.reference).string();
  std::error_code ec;
  fs::create_directories(runDir, ec);
  const std::string path = fs::absolute(fs::path(runDir) / "evaluator_spec.json").string();
  writeStreamAtomically(path, [&](std::ostream& o) { o << evaluatorSpecToJson(spec); });
  return path;
}

// --eval-spec: the spec as JSON text ("{...}") or the path of a file holding it.
EvaluatorSpec readJobSpec(const std::string& arg) {
  const size_t first = arg.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && arg[first] == '{') return evaluatorSpecFromJson(arg, "--eval-spec");
  std::ifstream in(arg, std::ios::binary);
  if (!in) throw Error(arg, "cannot read the evaluator spec (--eval-spec)");
  std::ostringstream text;
  text << in.rdbuf();
  return evaluatorSpecFromJson(text.str(), arg);
}

void printTable(const std::vector<GenerationRecord>& gens) {
  std::printf("%-4s %-10s %-14s %12s %12s %12s %9s %7s %6s %6s %6s\n", "gen", "phase", "ring", "best", "mean",
              "variance", "cv", "frames", "new", "hits", "failed");
  for (const auto& g : gens) {
    std::string ring;
    for (const auto& r : g.ring) ring += (ring.empty() ? "" : ",") + r;
    std::printf("%-4d %-10s %-14s %12.6g %12.6g %12.4g %9.4f%s %6d %6d %6d %6d\n", g.generation, g.phase.c_str(),
                ring.c_str(), g.best, g.mean, g.variance, g.cv, g.converged ? "*" : " ", g.frames, g.newShapes,
                g.cacheHits, g.failed);
  }
}

OptimizeProgressFn progressLine(bool quiet) {
  if (quiet) return {};
  const bool tty = isatty(STDERR_FILENO);
  struct State {
    std::chrono::steady_clock::time_point last{};
    std::string lastStage;
  };
  auto st = std::make_shared<State>();
  return [tty, st](const OptimizeProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    const bool milestone = p.stage != st->lastStage && (p.stage.rfind("generation", 0) == 0 || p.stage == "done");
    if (!tty && !milestone && now - st->last < std::chrono::seconds(15)) return;
    if (tty && !milestone && now - st->last < std::chrono::milliseconds(200)) return;
    st->last = now;
    st->lastStage = p.stage;
    std::string best;
    for (const auto& b : p.best) {
      char one[200];
      std::snprintf(one, sizeof one, "%s%s %.6g %s", best.empty() ? "" : ", ", b.objective.c_str(), b.value,
                    b.label.c_str());
      best += one;
    }
    char line[640];
    std::snprintf(line, sizeof line, "gen %d (%s): %lld done, %lld pending, %lld failed, %lld cache hits; best %s; %s",
                  p.generation, p.phase.c_str(), (long long)p.done, (long long)p.pending, (long long)p.failed,
                  (long long)p.cacheHits, best.empty() ? "-" : best.c_str(), p.stage.c_str());
    if (tty) {
      std::fprintf(stderr, "\r%-200.200s", line);
      if (p.stage == "done") std::fputc('\n', stderr);
    } else {
      std::fprintf(stderr, "%s\n", line);
    }
    std::fflush(stderr);
  };
}

}  // namespace

void addOptimize(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "optimize",
      "micro-genetic algorithm over morphs of parent shapes (the paper's A, B, C), resumable from RUN/store.sqlite");
  struct Args {
    std::vector<std::string> parents, objectives, places;
    std::string output, exportCsv, executor = "local", engine = "arrival", meshPreset;
    std::string slurmPartition, slurmAccount, slurmTime = "01:00:00", slurmMem, slurmExtra;
    std::vector<std::string> evalOne;
    std::string evalSpec, region, startFrom;
    EvaluatorSpec solver;
    FilmCoolingArgs film;
    OptimizeOptions opt;
    int workers = 0, slurmCpus = 1;
    double slurmPoll = 5;
    bool quiet = false, noReport = false;
  };
  auto x = std::make_shared<Args>();
  x->opt.morph.lattice.resolution = 60;
  x->solver.geometric.resolution = 96;
  cmd->add_option("PARENTS", x->parents, "parent shapes: mesh files or primitive specs (three in the paper)");
  cmd->add_option("-o,--output", x->output, "run folder (store.sqlite, paths/, evals/, report.html)");
  cmd->add_option("--place", x->places,
                  "placement of parent N: N:tx,ty,tz[,rx,ry,rz[,scale]] (N = 1, 2, ...; repeatable)");
  cmd->add_option("--objective", x->objectives,
                  "objective NAME[:min|max] (default min); give one, or two for a Pareto front. geometric: volume, "
                  "area, compactness, sphericity, symmetric_difference, mean_distance; openfoam: cd");
  cmd->add_option("--solver", x->solver.kind, "evaluator: geometric (default), openfoam or command")
      ->check(CLI::IsMember(evaluatorKinds()));
  cmd->add_option("--case", x->solver.flowCase,
                  "openfoam: drag (default; objective cd) or film-cooling (the parents are holes through the plate; "
                  "objectives eta and mdot)")
      ->check(CLI::IsMember(openFoamCases()));
  cmd->add_option("--region", x->region,
                  "morph only inside this solid (spec or mesh); the rest of each path's first shape is kept (default "
                  "for --case film-cooling: the hole's exit part, docs/FLOW.md)");
  cmd->add_option("--reference", x->solver.geometric.reference,
                  "geometric: reference shape (mesh file) for distance objectives");
  cmd->add_option("--eval-res", x->solver.geometric.resolution,
                  "geometric: lattice for symmetric_difference (default 96)")
      ->check(CLI::Range(8, 4096));
  cmd->add_option("--command", x->solver.command.command,
                  "command solver: run with the STL as $1 (and LM_SHAPE); prints name=value or writes results.json");
  cmd->add_option("--timeout", x->solver.timeoutSeconds, "seconds per evaluation")->check(positiveNumber());
  cmd->add_option("--re", x->solver.openfoam.re, "openfoam: Reynolds number (default 1e4)")->check(positiveNumber());
  cmd->add_flag("--laminar", x->solver.openfoam.laminar, "openfoam: laminar instead of k-omega SST");
  cmd->add_option("--iterations", x->solver.openfoam.iterations, "openfoam: simpleFoam iterations (default 400)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--average", x->solver.openfoam.averageWindow, "openfoam: Cd averaged over the last N iterations")
      ->check(CLI::Range(1, 1000000));
  addFlowMeshOptions(*cmd, x->solver.openfoam, x->meshPreset);
  addFilmCoolingOptions(*cmd, x->film);
  cmd->add_option("--np", x->solver.openfoam.np, "openfoam: MPI ranks per evaluation")->check(CLI::Range(1, 4096));

  addLatticeOptions(*cmd, x->opt.morph.lattice);
  cmd->add_option("--frames", x->opt.morph.frames, "frames K per morph path, equal pseudo-time (default 25)")
      ->check(CLI::Range(3, 10000));
  cmd->add_option("--tolerance", x->opt.morph.tolerance,
                  "a morph converges when the front is this many voxels from the target (0.5)")
      ->check(positiveNumber());
  cmd->add_option("--engine", x->engine, "morph engine: arrival (default) or pde")
      ->check(CLI::IsMember({"arrival", "pde"}));
  cmd->add_option("--threshold", x->opt.cvThreshold,
                  "converged when std/|mean| of objective 1 over a generation is below this (default 0.02)")
      ->check(positiveNumber());
  cmd->add_option("--max-generations", x->opt.maxGenerations, "generation limit per phase (default 10)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--explore", x->opt.exploreRounds, "exploration rounds after convergence (default 5, the paper)")
      ->check(CLI::Range(0, 1000));
  cmd->add_option("--seed", x->opt.seed, "run seed (mutations, per-evaluation seeds)");
  cmd->add_option("--mutate", x->opt.mutation.rate, "probability of moving a path's target before morphing (0: off)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--mutate-translate", x->opt.mutation.translate, "mutation shift, fraction of the shape size (0.1)")
      ->check(nonNegativeNumber());
  cmd->add_option("--mutate-rotate", x->opt.mutation.rotateDeg, "mutation rotation, degrees per axis (15)")
      ->check(nonNegativeNumber());
  cmd->add_option("--refine", x->opt.refineDelta,
                  "adaptive increments: insert frames between neighbours whose objective differs by more (0: off)")
      ->check(nonNegativeNumber());
  cmd->add_option("--refine-rounds", x->opt.refineRounds, "times a path may be refined (1)")->check(CLI::Range(1, 10));
  cmd->add_flag("--retry-failed", x->opt.retryFailed, "evaluate failed shapes again when resuming");
  // The defaults' figures come from the evaluators' measured repeatabilities, so the help cannot fall behind.
  const std::string tieHelp =
      "objective-1 differences below this fraction are ties: a path takes the first of its tied frames, and the run "
      "says so (default: objective 1's measured repeatability: " +
      measuredRepeatabilities() + ")";
  cmd->add_option("--tie-tolerance", x->opt.tieTolerance, tieHelp)->check(CLI::Range(0.0, 0.999));

  cmd->add_option("--executor", x->executor, "local (threads, default) or slurm (one sbatch per evaluation)")
      ->check(CLI::IsMember({"local", "slurm"}));
  cmd->add_option("-j,--workers", x->workers, "local: evaluations at once (default: half the cores, at least 1)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--slurm-partition", x->slurmPartition, "slurm: partition");
  cmd->add_option("--slurm-account", x->slurmAccount, "slurm: account");
  cmd->add_option("--slurm-time", x->slurmTime, "slurm: time limit per job (01:00:00)");
  cmd->add_option("--slurm-mem", x->slurmMem, "slurm: memory per job (e.g. 4G)");
  cmd->add_option("--slurm-cpus", x->slurmCpus, "slurm: cpus per job (1)")->check(CLI::Range(1, 4096));
  cmd->add_option("--slurm-poll", x->slurmPoll, "slurm: seconds between squeue polls (5)")->check(positiveNumber());
  cmd->add_option("--slurm-extra", x->slurmExtra, "slurm: extra lines for the job script (e.g. '#SBATCH --qos=x')");
  cmd->add_option("--export-csv", x->exportCsv, "write the store as CSV (one line per shape) after the run");
  cmd->add_flag("--no-report", x->noReport, "do not write RUN/report.html at the end");
  cmd->add_option("--eval-one", x->evalOne,
                  "internal (Slurm jobs): evaluate STL WORKDIR SEED, write WORKDIR/result.json")
      ->expected(3);
  cmd->add_option("--eval-spec", x->evalSpec,
                  "internal (Slurm jobs): with --eval-one, the evaluator spec as a JSON file or JSON text (instead of "
                  "the evaluator flags)");
  cmd->add_option("--start-from", x->startFrom,
                  "internal (Slurm jobs): with --eval-one, warm start from this finished case (only read); the job "
                  "script sets it as LM_START_FROM")
      ->envname("LM_START_FROM");
  cmd->add_flag("-q,--quiet", x->quiet, "no progress line");

  cmd->callback([x, cmd] {
    const bool film = x->solver.kind == "openfoam" && x->solver.flowCase == "film-cooling";
    const FlagNames flags = evaluatorFlags("--eval-res");
    if (film)
      x->solver.filmCooling =
          withFlagNames(flags, [&] { return filmCoolingFromFlags(*cmd, x->film, x->solver.openfoam, x->meshPreset); });
    else
      applyFlowMeshOptions(*cmd, x->solver.openfoam, x->meshPreset);
    std::vector<ObjectiveSpec> objs;
    for (const auto& o : x->objectives) objs.push_back(withFlagNames(flags, [&] { return parseObjective(o); }));
    // The cases' own objectives: drag minimises cd; film cooling maximises eta and minimises the coolant flow.
    if (objs.empty() && x->solver.kind == "openfoam") objs = {{"cd", false}};
    if (x->objectives.empty() && film) objs = {{"eta", true}, {"mdot", false}};
    x->solver.objectives = objs;

    if (!x->evalOne.empty()) {  // one evaluation, for a Slurm job
      auto ev = x->evalSpec.empty() ? withFlagNames(flags, [&] { return makeEvaluator(x->solver); })
                                    : makeEvaluator(readJobSpec(x->evalSpec));
      const std::string work = x->evalOne[1];
      std::error_code ec;
      fs::create_directories(work, ec);
      const uint64_t seed = std::stoull(x->evalOne[2]);
      Evaluation e = x->startFrom.empty() ? ev->evaluate(x->evalOne[0], work, seed)
                                          : ev->evaluateFrom(x->evalOne[0], work, seed, StartHint{x->startFrom});
      if (e.workDir.empty()) e.workDir = work;
      writeStreamAtomically((fs::path(work) / "result.json").string(),
                            [&](std::ostream& o) { o << evaluationToJson(e); });
      return;
    }

    if (x->output.empty()) throw Error("-o", "give the run folder with -o RUN");
    if (x->parents.empty() && !x->exportCsv.empty()) {  // export an existing run's store only
      if (!fs::exists(fs::path(x->output) / "store.sqlite"))
        throw Error(x->output, "no design run here (store.sqlite is missing)");
      EvalStore st((fs::path(x->output) / "store.sqlite").string());
      st.exportCsv(x->exportCsv);
      std::printf("wrote %s\n", x->exportCsv.c_str());
      return;
    }
    if (objs.empty())
      throw Error("--objective", "give the objective(s) to optimise, e.g. --objective symmetric_difference");
    if (objs.size() > 2) throw Error("--objective", "at most two objectives");
    if (x->parents.size() < 2) throw Error("PARENTS", "give at least two parent shapes (the paper uses three: A B C)");

    OptimizeOptions opt = x->opt;
    opt.runDir = x->output;
    opt.objectives = objs;
    opt.morph.engine = x->engine == "pde" ? MorphEngine::Pde : MorphEngine::Arrival;
    if (!x->region.empty()) opt.morph.region = loadSolid(x->region);
    // Film cooling morphs the hole's exit only (figure 15): the plenum side of the hole stays the parent's.
    if (film && x->region.empty()) opt.morph.region = filmCoolingRegion(x->solver.filmCooling.geometry);
    std::vector<std::string> place(x->parents.size());
    for (const auto& p : x->places) {
      const auto c = p.find(':');
      size_t idx = 0;
      try {
        idx = std::stoul(p.substr(0, c));
      } catch (const std::exception&) {
        idx = 0;
      }
      if (c == std::string::npos || idx < 1 || idx > x->parents.size())
        throw Error("--place", "'" + p + "': expected N:tx,ty,tz[,rx,ry,rz[,scale]] with N = 1.." +
                                   std::to_string(x->parents.size()));
      place[idx - 1] = p.substr(c + 1);
    }
    for (size_t i = 0; i < x->parents.size(); ++i) {
      ParentSpec ps{x->parents[i], loadSolid(x->parents[i])};
      if (!place[i].empty()) {
        ps.solid = ps.solid.transformed(parsePlacement(place[i], "--place"));
        ps.source += " @ " + place[i];
      }
      opt.parents.push_back(ps);
    }

    {
      std::shared_ptr<Evaluator> ev = withFlagNames(flags, [&] { return makeEvaluator(x->solver); });
      std::unique_ptr<Executor> ex;
      if (x->executor == "slurm") {
        SlurmOptions so;
        so.command =
            quote(selfExe()) + " optimize --eval-spec " + quote(writeJobSpec(x->solver, x->output)) + " --eval-one";
        so.partition = x->slurmPartition;
        so.account = x->slurmAccount;
        so.time = x->slurmTime;
        so.memory = x->slurmMem;
        so.cpus = x->slurmCpus;
        so.pollSeconds = x->slurmPoll;
        so.extra = x->slurmExtra;
        ex = makeSlurmExecutor(so);
      } else {
        int w = x->workers;
        if (w <= 0) w = std::max(1, int(std::thread::hardware_concurrency()) / 2);
        ex = makeLocalExecutor(ev, w);
      }
      const OptimizeResult r =
          withFlagNames(optimizeFlags(), [&] { return optimize(opt, *ev, *ex, progressLine(x->quiet)); });
      // The run's evaluator as JSON (Slurm jobs read it; `levelmorph report RUN --gci` reruns its settings),
      // written once the store has accepted the settings.
      if (x->executor != "slurm") writeJobSpec(x->solver, x->output);
      printTable(r.generations);
      EvalStore st((fs::path(x->output) / "store.sqlite").string());
      if (auto best = st.get(r.bestId)) {
        std::printf("best: #%lld %s = %.6g (generation %d, path %s, frame %d): %s\n", (long long)r.bestId,
                    objs[0].name.c_str(), r.best, best->lineage.generation, best->lineage.path.c_str(),
                    best->lineage.frame, best->lineage.stl.c_str());
      }
      if (!r.tiedWithBest.empty()) {
        std::printf("tied with the best within %.3g %%:", 100 * r.tieTolerance);
        for (int64_t id : r.tiedWithBest) std::printf(" #%lld", (long long)id);
        std::printf("\n");
      }
      for (const auto& t : r.ties) std::printf("tie: %s\n", t.c_str());
      if (!r.pareto.empty()) std::printf("pareto front: %zu shapes\n", r.pareto.size());
      std::printf(
          "%s; %lld evaluations run, %lld served from the store, %lld reused from an earlier run%s\n",
          r.stopReason.c_str(), (long long)r.evaluations, (long long)r.cacheHits, (long long)r.reused,
          r.resetRunning ? (", " + std::to_string(r.resetRunning) + " interrupted evaluations re-run").c_str() : "");
      if (!x->noReport) {
        const ReportSummary rep = writeReport(x->output);
        std::printf("wrote %s\n", rep.path.c_str());
      }
    }
    if (!x->exportCsv.empty()) {
      EvalStore st((fs::path(x->output) / "store.sqlite").string());
      st.exportCsv(x->exportCsv);
      std::printf("wrote %s\n", x->exportCsv.c_str());
    }
    (void)cmd;
  });
}

}  // namespace lm::cli
