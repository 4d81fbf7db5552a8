// levelmorph run script.lua [args...]: runs a Lua script with the lm operations (docs/SCRIPTING.md).
#include <cstdio>

#include "cli_common.h"
#include "levelmorph/lua.h"

namespace lm::cli {

void addRun(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "run a Lua script (lm.sphere, lm.morph, ...; see docs/SCRIPTING.md)");
  struct Args {
    std::string script;
    std::vector<std::string> args;
    bool sandbox = false;
    double timeLimit = 0, memoryLimit = 0;
  };
  auto x = std::make_shared<Args>();
  cmd->add_flag("--sandbox", x->sandbox,
                "for scripts you did not write: only Lua's base, string, table, math and utf8 libraries and lm "
                "without lm.command (no io, os, debug, require of modules); give it before the script");
  cmd->add_option("--time-limit", x->timeLimit,
                  "stop the script after this many seconds (checked between Lua instructions and between the "
                  "steps of lm.voxelise and lm.morph); 0: none")
      ->check(nonNegativeNumber());
  cmd->add_option("--memory-limit", x->memoryLimit,
                  "MiB a grid made by lm.voxelise or lm.morph may need (a larger res is an error before anything "
                  "is allocated); 0: 80% of this machine's memory")
      ->check(nonNegativeNumber());
  cmd->add_option("script", x->script, "Lua 5.4 script")->required();
  cmd->add_option("args", x->args, "arguments for the script: arg[1], arg[2], ... (after --, options too)");
  cmd->prefix_command();  // everything after the script belongs to the script, dashes included
  cmd->callback([x, cmd] {
    std::vector<std::string> args = x->args;
    for (const std::string& r : cmd->remaining()) args.push_back(r);
    lua::RunOptions opt;
    opt.sandbox = x->sandbox;
    opt.timeLimit = x->timeLimit;
    opt.memoryLimit = x->memoryLimit * (1 << 20);
    lua::runFile(x->script, args, opt);
  });
}

}  // namespace lm::cli
