// Lua 5.4 scripting: what `levelmorph run script.lua [args]` does (the seed's section 2.4: morph and mesh
// automation by Lua scripts). Scripts see the operations of include/levelmorph/api.h as the global table
// `lm` (also `require("levelmorph")`), their arguments as `arg[1..n]` and `...`, and Lua's standard
// libraries (or the sandbox's: RunOptions). See docs/SCRIPTING.md.
//
// A script cannot crash the program: wrong argument types, library errors (lm::Error), out-of-memory and
// any other C++ exception become Lua errors carrying the script's file and line, which a script may catch
// with pcall; an uncaught one comes back from runFile as lm::Error.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace lm::lua {

/// @brief What a script may do (docs/SCRIPTING.md, "What a script can do"). By default a script is trusted like
/// any program the user runs: all of Lua's standard libraries (io, os, debug, package) and every lm
/// operation. The sandbox is for scripts one did not write: only Lua's base (without loadfile and
/// dofile), string, table, math and utf8 libraries, require gives only levelmorph, and lm without
/// lm.command (a shell command). In both, chunks load as text only (no precompiled bytecode), and no
/// script -- debug library included -- can crash the program.
struct RunOptions {
  bool sandbox = false;
  // When > 0, the script fails with "instruction limit reached" after about this many Lua VM
  // instructions (time spent inside lm operations is not counted). With the debug library a script can
  // remove the limit; the sandbox has none. The fuzzer uses it.
  long long instructionLimit = 0;
  // When > 0, the script fails with "time limit reached" once it has run this many seconds. Checked
  // between Lua instructions, at the progress points of lm.voxelise and lm.morph (each block of leaves,
  // each frame) and while the result is converted; any other lm operation runs to its end first.
  // Wall-clock time: a script near the limit may finish on one run and fail on another.
  double timeLimit = 0;
  // When > 0, bytes a grid made by lm.voxelise or lm.morph may need (LatticeOptions::memoryLimit): a
  // larger res or finer voxel is an error before anything is allocated. 0: 80% of physical memory.
  double memoryLimit = 0;
};

/// @brief Runs the script at `path`.
/// @param path     the script
/// @param args     the script's arguments (arg[1..n] and `...`)
/// @param options  sandbox, instruction, time and memory limits
/// @return the script's first return value converted to JSON (tables with keys 1..n become arrays, other
/// tables objects, userdata their description; nil -> null)
/// @throw lm::Error(source = "path:line", problem = message) for an uncaught Lua error (or a syntax
/// error); lm::Error(path, ...) when the file cannot be read; lm::Error("lua", ...) when no Lua state
/// can be created or its libraries opened
nlohmann::json runFile(const std::string& path, const std::vector<std::string>& args = {},
                       const RunOptions& options = {});
/// @brief The same for a chunk of code.
/// @param code       the Lua source (text only, no bytecode)
/// @param chunkName  names it in error messages ("name:line: ...")
/// @throw lm::Error as runFile() does for an uncaught Lua error, a syntax error or no Lua state
nlohmann::json runString(const std::string& code, const std::string& chunkName = "script",
                         const std::vector<std::string>& args = {}, const RunOptions& options = {});

/// @brief What the bindings register: "NAME" for module functions, "Solid.NAME", "Grid.NAME", "Mesh.NAME",
/// "Objective.NAME" for methods; "Solid.__add" etc. for metamethods. Used by the test that checks the
/// operations table against both bindings.
std::vector<std::string> registeredNames();

}  // namespace lm::lua
