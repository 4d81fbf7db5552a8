// levelmorph evaluate SHAPE|MORPH_DIR: objectives of one shape or of every frame of a morph.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluation_json.h"
#include "levelmorph/evaluator_spec.h"
#include "levelmorph/openfoam.h"

namespace lm::cli {

namespace {

namespace fs = std::filesystem;

void writeText(const fs::path& p, const std::string& text) {
  writeStreamAtomically(p.string(), [&](std::ostream& o) { o << text; });
}

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// A fresh, empty work folder for one evaluation.
void freshDir(const fs::path& d) {
  std::error_code ec;
  fs::remove_all(d, ec);
  fs::create_directories(d, ec);
  if (ec) throw Error(d.string(), "cannot create the work folder: " + ec.message());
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
  cmd->add_option("--re", x->of.re, "Reynolds number on the reference length (default 1e4)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--laminar", x->of.laminar, "laminar simpleFoam (low Re) instead of k-omega SST");
  cmd->add_option("--np", x->of.np, "MPI ranks for simpleFoam (default 1: serial)")->check(CLI::Range(1, 4096));
  cmd->add_option("--iterations", x->of.iterations,
                  "simpleFoam iterations (default 400; the paper uses at least 300); doubled once if Cd has not "
                  "converged")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--average", x->of.averageWindow, "Cd is averaged over the last N iterations (default 100)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--ref-area", x->of.refArea, "reference area (default: the frontal area of the shape)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--ref-length", x->of.refLength, "reference length for Re (default: larger of the y, z extents)")
      ->check(CLI::PositiveNumber);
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
  cmd->add_option("--timeout", x->timeout, "seconds per evaluation (default 3600)")->check(CLI::PositiveNumber);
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
      freshDir(work);
      const Evaluation e = ev->evaluate(x->shape, work.string(), 0);
      writeText(work / "result.json", evaluationToJson(e, ev->name(), x->shape));
      std::printf("%s: %s\n", x->shape.c_str(), summaryLine(*ev, e).c_str());
      std::printf("wrote %s (%.1f s)\n", (work / "result.json").string().c_str(), e.seconds);
      if (!e.ok()) throw Error(x->shape, "evaluation failed (case kept in " + work.string() + ")");
      return;
    }

    // --- A morph folder: every frame ---
    const fs::path frames = shape / "frames";
    if (!fs::is_directory(frames, ec))
      throw Error(x->shape, "not a morph folder (no frames/ inside); give an STL or a levelmorph morph output");
    std::vector<fs::path> stls;
    for (const auto& f : fs::directory_iterator(frames, ec))
      if (f.path().extension() == ".stl") stls.push_back(f.path());
    std::sort(stls.begin(), stls.end());
    if (stls.empty()) throw Error(frames.string(), "no .stl frames");
    std::vector<size_t> pick;
    for (size_t i = 0; i < stls.size(); i += size_t(x->every)) pick.push_back(i);
    if (pick.back() != stls.size() - 1) pick.push_back(stls.size() - 1);
    const fs::path work = x->output.empty() ? shape / "eval" : fs::path(x->output);
    fs::create_directories(work, ec);

    nlohmann::json out;
    out["evaluator"] = ev->name();
    if (x->sizeDomain && x->solver == "openfoam") {
      std::printf("sizing the domain on %s and %s ...\n", stls.front().filename().c_str(),
                  stls.back().filename().c_str());
      std::fflush(stdout);
      // The drag evaluator's own options: the spec's with its timeout applied.
      const OpenFoamOptions& of = dynamic_cast<const OpenFoamDragEvaluator&>(*ev).options();
      const DomainSizing ds = sizeDomain({stls.front().string(), stls.back().string()}, (work / "sizing").string(), of);
      std::printf("domain: lateral %.3g body sizes after %d round(s)%s%s\n", ds.domain.lateral, ds.rounds,
                  ds.ok ? "" : "; ", ds.note.c_str());
      spec.openfoam.domain = ds.domain;
      ev = withFlagNames(flags, [&] { return makeEvaluator(spec); });
      out["domain"] = {{"upstream", ds.domain.upstream},
                       {"downstream", ds.domain.downstream},
                       {"lateral", ds.domain.lateral},
                       {"sizing_rounds", ds.rounds},
                       {"sizing_ok", ds.ok},
                       {"wall_disturbances", ds.deficits}};
    }
    out["frames"] = nlohmann::json::array();
    std::string csv = "index,frame,status";
    for (const auto& n : ev->objectiveNames()) csv += "," + n;
    csv += ",seconds,cells,iterations,reason\n";
    int done = 0;
    for (size_t i : pick) {
      const std::string stem = stls[i].stem().string();
      const fs::path dir = work / stem;
      freshDir(dir);
      const Evaluation e = ev->evaluate(stls[i].string(), dir.string(), uint64_t(i));
      writeText(dir / "result.json", evaluationToJson(e, ev->name(), stls[i].string()));
      done += e.ok();
      std::printf("%s: %s  [%.0f s]\n", stem.c_str(), summaryLine(*ev, e).c_str(), e.seconds);
      std::fflush(stdout);
      nlohmann::json j = evaluationToJsonValue(e, ev->name(), "frames/" + stls[i].filename().string());
      j["index"] = i;
      out["frames"].push_back(j);
      csv += std::to_string(i) + ",frames/" + stls[i].filename().string() + "," + (e.ok() ? "done" : "failed");
      for (const auto& n : ev->objectiveNames()) csv += "," + (e.objectives.count(n) ? num(e.objectives.at(n)) : "");
      auto d = [&](const char* k) { return e.diagnostics.count(k) ? num(e.diagnostics.at(k)) : std::string(); };
      std::string reason = e.reason;
      for (char& c : reason)
        if (c == ',' || c == '\n') c = ';';
      csv += "," + num(e.seconds) + "," + d("cells") + "," + d("iterations") + "," + reason + "\n";
      // Written after every frame, so a long run can be watched and an interrupted one keeps its results.
      writeText(shape / "evaluation.json", out.dump(2) + "\n");
      writeText(shape / "evaluation.csv", csv);
    }
    std::printf("%d of %zu frames evaluated; wrote %s and evaluation.csv\n", done, pick.size(),
                (shape / "evaluation.json").string().c_str());
    if (done == 0) throw Error(x->shape, "every evaluation failed (cases kept in " + work.string() + ")");
  });
}

}  // namespace lm::cli
