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
  };
  auto x = std::make_shared<Args>();
  cmd->add_flag("--sandbox", x->sandbox,
                "for scripts you did not write: only Lua's base, string, table, math and utf8 libraries and lm "
                "without lm.command (no io, os, debug, require of modules); give it before the script");
  cmd->add_option("script", x->script, "Lua 5.4 script")->required();
  cmd->add_option("args", x->args, "arguments for the script: arg[1], arg[2], ... (after --, options too)");
  cmd->prefix_command();  // everything after the script belongs to the script, dashes included
  cmd->callback([x, cmd] {
    std::vector<std::string> args = x->args;
    for (const std::string& r : cmd->remaining()) args.push_back(r);
    lua::runFile(x->script, args, lua::RunOptions{x->sandbox});
  });
}

}  // namespace lm::cli
