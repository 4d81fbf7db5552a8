// levelmorph evaluate SHAPE|MORPH_DIR: objectives of one shape or of every frame of a morph. The work is
// the design layer's (frame_evaluation.h); this file reads the flags and prints.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli_common.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluator_spec.h"
#include "levelmorph/frame_evaluation.h"
#include "levelmorph/openfoam.h"

namespace lm::cli {

namespace {

namespace fs = std::filesystem;

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string summaryLine(const Evaluator& ev, const Evaluation& e) {
  std::string s;
  if (!e.ok()) return "FAILED: " + e.reason;
  for (const auto& n : ev.objectiveNames())
    if (e.objectives.count(n)) s += (s.empty() ? "" : ", ") + n + " = " + num(e.objectives.at(n));
  if (s.empty())
    for (const auto& [k, v] : e.objectives) s += (s.empty() ? "" : ", ") + k + " = " + num(v);
  auto d = [&](const char* k) { return e.diagnostics.count(k) ? e.diagnostics.at(k) : NAN; };
  if (e.diagnostics.count("cells")) {
    s += "  (" + num(d("cells")) + " cells, " + num(d("iterations")) + " iterations";
    if (e.diagnostics.count("layer_coverage")) s += ", layers " + num(std::round(100 * d("layer_coverage"))) + "%";
    if (e.diagnostics.count("blowing_ratio"))
      s += ", M " + num(d("blowing_ratio")) + ", DR " + num(d("density_ratio")) + ", I " +
           num(d("momentum_flux_ratio")) + ", Cd " + num(d("discharge_coefficient"));
    s += ")";
  }
  if (!e.note.empty()) s += "  note: " + e.note;
  return s;
}

}  // namespace

void addEvaluate(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "evaluate",
      "objectives of a shape (STL) or of every frame of a morph folder: OpenFOAM drag, geometric, or a command");
  struct Args {
    std::string shape, solver = "openfoam", flowCase = "drag", output, objective = "volume", reference, command;
    std::string meshPreset;
    OpenFoamOptions of;
    FilmCoolingArgs film;
    int every = 1, resolution = 128;
    double timeout = 0;
    bool sizeDomain = false, quiet = false;
  };
  auto x = std::make_shared<Args>();
  cmd->add_option("SHAPE", x->shape, "a shape (.stl/.obj) or a morph folder (with frames/ and summary.json)")
      ->required();
  cmd->add_option("--solver", x->solver, "openfoam (default), geometric or command")
      ->check(CLI::IsMember({"openfoam", "geometric", "command"}));
  cmd->add_option("--case", x->flowCase,
                  "OpenFOAM case: drag (external aerodynamics, flow along +x) or film-cooling (the shape is a hole "
                  "through the plate; objectives eta and mdot)")
      ->check(CLI::IsMember(openFoamCases()));
  cmd->add_option("-o,--output", x->output,
                  "work folder (the OpenFOAM case; for a morph folder, one sub-folder per frame). Default: "
                  "SHAPE.eval/ or MORPH/eval/");
  cmd->add_option("--re", x->of.re, "Reynolds number on the reference length (default 1e4)")->check(positiveNumber());
  cmd->add_flag("--laminar", x->of.laminar, "laminar simpleFoam (low Re) instead of k-omega SST");
  cmd->add_option("--np", x->of.np, "MPI ranks for simpleFoam (default 1: serial)")->check(CLI::Range(1, 4096));
  cmd->add_option("--iterations", x->of.iterations,
                  "simpleFoam iterations (default 400; the paper uses at least 300); doubled once if Cd has not "
                  "converged")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--average", x->of.averageWindow, "Cd is averaged over the last N iterations (default 100)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--ref-area", x->of.refArea, "reference area (default: the frontal area of the shape)")
      ->check(positiveNumber());
  cmd->add_option("--ref-length", x->of.refLength, "reference length for Re (default: larger of the y, z extents)")
      ->check(positiveNumber());
  addFlowMeshOptions(*cmd, x->of, x->meshPreset);
  addFilmCoolingOptions(*cmd, x->film);
  cmd->add_flag("--size-domain", x->sizeDomain,
                "morph folders: first simulate the first and last frames and widen the domain until the wake "
                "does not reach the side walls (the paper's procedure)");
  cmd->add_option("--every", x->every, "morph folders: evaluate every N-th frame (and the last)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--objective", x->objective,
                  "geometric: comma list of volume, area, compactness, sphericity, symmetric_difference, "
                  "mean_distance; command: the names expected")
      ->default_str("volume");
  cmd->add_option("--reference", x->reference, "geometric: reference shape for the distance objectives");
  cmd->add_option("--res", x->resolution, "geometric: lattice for symmetric_difference (default 128)")
      ->check(CLI::Range(8, 4096));
  cmd->add_option("--command", x->command,
                  "command solver: shell command run in the work folder with the STL as $1 and LM_SHAPE; prints "
                  "name=value lines or writes results.json");
  cmd->add_option("--timeout", x->timeout, "seconds per evaluation (default 3600)")->check(positiveNumber());
  cmd->add_flag("-q,--quiet", x->quiet, "only the result lines");

  cmd->callback([x, cmd] {
    const bool film = x->solver == "openfoam" && x->flowCase == "film-cooling";
    if (!film) applyFlowMeshOptions(*cmd, x->of, x->meshPreset);
    const FlagNames flags = evaluatorFlags("--res");
    EvaluatorSpec spec;
    spec.kind = x->solver;
    spec.flowCase = x->flowCase;
    spec.timeoutSeconds = x->timeout;
    spec.openfoam = x->of;
    if (film)
      spec.filmCooling =
          withFlagNames(flags, [&] { return filmCoolingFromFlags(*cmd, x->film, x->of, x->meshPreset); });
    spec.geometric.reference = x->reference;
    spec.geometric.resolution = x->resolution;
    spec.command.command = x->command;
    // --objective is a list of names for geometric (default volume) and, when given, for command; the
    // drag case has its own (cd).
    if (x->solver == "geometric" || (x->solver == "command" && cmd->count("--objective")))
      spec.objectives = withFlagNames(flags, [&] { return parseObjectiveList(x->objective); });
    std::unique_ptr<Evaluator> ev = withFlagNames(flags, [&] { return makeEvaluator(spec); });
    std::error_code ec;
    const fs::path shape(x->shape);
    if (!fs::exists(shape, ec)) throw Error(x->shape, "no such file or folder");

    if (!fs::is_directory(shape, ec)) {
      // --- One shape ---
      const fs::path work = x->output.empty() ? fs::path(x->shape + ".eval") : fs::path(x->output);
      const Evaluation e = evaluateInFreshFolder(*ev, x->shape, work.string(), 0);
      std::printf("%s: %s\n", x->shape.c_str(), summaryLine(*ev, e).c_str());
      std::printf("wrote %s (%.1f s)\n", (work / "result.json").string().c_str(), e.seconds);
      if (!e.ok()) throw Error(x->shape, "evaluation failed (case kept in " + work.string() + ")");
      return;
    }

    // --- A morph folder: every frame ---
    FrameEvaluationOptions fo;
    fo.every = x->every;
    fo.workDir = x->output;
    fo.sizeDomain = x->sizeDomain;
    FrameEvaluationEvents events;
    events.sizing = [](const std::string& first, const std::string& last) {
      std::printf("sizing the domain on %s and %s ...\n", first.c_str(), last.c_str());
      std::fflush(stdout);
    };
    events.sized = [](const DomainSizing& ds) {
      std::printf("domain: lateral %.3g body sizes after %d round(s)%s%s\n", ds.domain.lateral, ds.rounds,
                  ds.ok ? "" : "; ", ds.note.c_str());
    };
    events.frame = [](const Evaluator& e, const FrameEvaluation& f) {
      const std::string stem = fs::path(f.stl).stem().string();
      std::printf("%s: %s  [%.0f s]\n", stem.c_str(), summaryLine(e, f.evaluation).c_str(), f.evaluation.seconds);
      std::fflush(stdout);
    };
    const MorphFolderEvaluation r = evaluateMorphFolder(
        x->shape, std::move(ev), spec, fo, events,
        [&](const EvaluatorSpec& s) { return withFlagNames(flags, [&] { return makeEvaluator(s); }); });
    const int done = r.succeeded();
    std::printf("%d of %zu frames evaluated; wrote %s and evaluation.csv\n", done, r.frames.size(), r.summary.c_str());
    if (done == 0) throw Error(x->shape, "every evaluation failed (cases kept in " + r.workDir + ")");
  });
}

}  // namespace lm::cli
