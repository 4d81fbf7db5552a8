// Lua 5.4 scripting: what `levelmorph run script.lua [args]` does (the seed's section 2.4: morph and mesh
// automation by Lua scripts). Scripts see the operations of include/levelmorph/api.h as the global table
// `lm` (also `require("levelmorph")`), their arguments as `arg[1..n]` and `...`, and Lua's standard
// libraries. See docs/SCRIPTING.md.
//
// A script cannot crash the program: wrong argument types, library errors (lm::Error), out-of-memory and
// any other C++ exception become Lua errors carrying the script's file and line, which a script may catch
// with pcall; an uncaught one comes back from runFile as lm::Error.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace lm::lua {

// Runs the script at `path` with `args`. Returns the script's first return value converted to JSON
// (tables with keys 1..n become arrays, other tables objects, userdata their description; nil -> null).
// Throws lm::Error(source = "path:line", problem = message) for an uncaught Lua error (or a syntax error),
// and lm::Error(path, ...) when the file cannot be read.
nlohmann::json runFile(const std::string& path, const std::vector<std::string>& args = {});
// The same for a chunk of code; `chunkName` names it in error messages ("name:line: ...").
nlohmann::json runString(const std::string& code, const std::string& chunkName = "script",
                         const std::vector<std::string>& args = {});

// What the bindings register: "NAME" for module functions, "Solid.NAME", "Grid.NAME", "Mesh.NAME",
// "Objective.NAME" for methods; "Solid.__add" etc. for metamethods. Used by the test that checks the
// operations table against both bindings.
std::vector<std::string> registeredNames();

}  // namespace lm::lua
