// levelmorph report RUN: RUN/report.html (SVG plots of a design run) and optionally the store as CSV.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_common.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluation_json.h"
#include "levelmorph/grid_study.h"
#include "levelmorph/report.h"
#include "levelmorph/store.h"

namespace lm::cli {

namespace {

// --gci: the run's parents and best shape on three mesh levels, with the run's own settings (the spec
// levelmorph optimize wrote as RUN/evaluator_spec.json, or --gci-spec): the drag or the film-cooling case.
void gridStudy(const std::string& run, const std::string& specPath, std::vector<std::string> levels) {
  const std::string path = specPath.empty() ? (std::filesystem::path(run) / "evaluator_spec.json").string() : specPath;
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw Error(path, "cannot read the run's evaluator spec (runs before issue 15 have none: give --gci-spec FILE)");
  std::ostringstream text;
  text << in.rdbuf();
  const EvaluatorSpec spec = evaluatorSpecFromJson(text.str(), path);
  const FlagNames flags = {{"kind", "--gci"}, {"mesh", "--gci-levels"}};
  if (levels.empty()) levels = withFlagNames(flags, [&] { return defaultGridLevels(spec); });
  const auto studyLevels = withFlagNames(flags, [&] { return presetLevels(spec, levels); });
  std::printf("grid study: %s levels", run.c_str());
  for (const auto& l : levels) std::printf(" %s", l.c_str());
  std::printf("\n");
  std::fflush(stdout);
  const GridStudy g = runGridStudy(run, studyLevels, [](const GridStudyShape& s) {
    std::printf("%-18s #%-5lld", s.label.c_str(), (long long)s.shapeId);
    for (size_t i = 0; i < s.values.size(); ++i) std::printf(" %10.5g (%6.0f cells)", s.values[i], s.cells[i]);
    if (s.gci.ok)
      std::printf("  p %.3g, extrapolated %.5g, GCI_fine %.3g %%%s%s\n", s.gci.p, s.gci.extrapolated,
                  100 * s.gci.gciFine, s.gci.note.empty() ? "" : "; ", s.gci.note.c_str());
    else
      std::printf("  no GCI: %s\n", s.gci.note.c_str());
    std::fflush(stdout);
  });
  std::printf("wrote %s\n", g.path.c_str());
}

}  // namespace

void addReport(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "HTML report of a design run (levelmorph optimize): plots, lineage, shapes");
  struct Args {
    std::string run, output, csv, gciSpec;
    std::vector<std::string> gciLevels;  // empty: the case's (defaultGridLevels)
    bool gci = false;
    ReportOptions opt;
  };
  auto x = std::make_shared<Args>();
  cmd->add_option("RUN", x->run, "the run folder of levelmorph optimize")->required();
  cmd->add_option("-o,--output", x->output, "page to write (default RUN/report.html)");
  cmd->add_option("--pictures", x->opt.pictures, "best shapes pictured (default 6)")->check(CLI::Range(0, 100));
  cmd->add_option("--csv", x->csv, "also write the store as CSV, one line per shape");
  cmd->add_flag("--gci", x->gci,
                "first evaluate the parents and the best shape on three mesh levels (OpenFOAM drag and film-cooling "
                "runs) and add the grid convergence index of objective 1 to the report (RUN/gci.json; finished "
                "levels are reused)");
  cmd->add_option("--gci-levels", x->gciLevels,
                  "--gci: three mesh presets, coarse to fine (default: drag coarse default fine; film cooling "
                  "coarse medium fine)")
      ->expected(3);
  cmd->add_option("--gci-spec", x->gciSpec, "--gci: the evaluator spec (JSON) when RUN has no evaluator_spec.json");
  cmd->callback([x] {
    if (x->gci) gridStudy(x->run, x->gciSpec, x->gciLevels);
    ReportOptions o = x->opt;
    o.output = x->output;
    const ReportSummary s = writeReport(x->run, o);
    std::printf("wrote %s: %d plots, %d generations, %d shapes\n", s.path.c_str(), s.plots, s.generations, s.shapes);
    if (!x->csv.empty()) {
      EvalStore st((std::filesystem::path(x->run) / "store.sqlite").string());
      st.exportCsv(x->csv);
      std::printf("wrote %s\n", x->csv.c_str());
    }
  });
}

}  // namespace lm::cli
