// levelmorph report RUN: RUN/report.html (SVG plots of a design run) and optionally the store as CSV.
#include <cstdio>
#include <filesystem>

#include "cli_common.h"
#include "levelmorph/report.h"
#include "levelmorph/store.h"

namespace lm::cli {

void addReport(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "HTML report of a design run (levelmorph optimize): plots, lineage, shapes");
  struct Args {
    std::string run, output, csv;
    ReportOptions opt;
  };
  auto x = std::make_shared<Args>();
  cmd->add_option("RUN", x->run, "the run folder of levelmorph optimize")->required();
  cmd->add_option("-o,--output", x->output, "page to write (default RUN/report.html)");
  cmd->add_option("--pictures", x->opt.pictures, "best shapes pictured (default 6)")->check(CLI::Range(0, 100));
  cmd->add_option("--csv", x->csv, "also write the store as CSV, one line per shape");
  cmd->callback([x] {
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
