// libFuzzer entry point for the Lua loader and the bindings: any bytes, run as a script in the sandbox
// (no io/os or lm.command; the lm operations still write the files a script names, so scripts/fuzz runs
// it in a scratch folder) with an instruction limit, must either run or fail with lm::Error (a script's
// own error message may hold newlines, so lines are not checked).
// A script may ask for any amount of honest work (lm.voxelise at res = 2229 takes over 30 s under the
// sanitizers), which is not a finding: the time and grid-memory limits stop it well inside libFuzzer's
// -timeout and -rss_limit_mb, so what times out there is a hang the limits do not reach. The grid limit
// is the bound between two checks of the time limit: a grid's rasterisation and a morph's solve have
// none inside them.
// A binary chunk must never run. A crash, a sanitizer report or another exception is a finding.
#include <cstdint>
#include <string>

#include "levelmorph/error.h"
#include "levelmorph/lua.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string code(reinterpret_cast<const char*>(data), size);
  lm::lua::RunOptions opt;
  opt.sandbox = true;
  opt.instructionLimit = 200000;
  opt.timeLimit = 5;
  opt.memoryLimit = 16.0 * (1 << 20);
  try {
    lm::lua::runString(code, "fuzz.lua", {}, opt);
    if (code.rfind("\x1bLua", 0) == 0) __builtin_trap();  // a binary chunk ran
  } catch (const lm::Error&) {
  }
  return 0;
}
