// libFuzzer entry point for the primitive spec parser: any text must either parse to a solid whose
// description parses again (descriptions of primitives are specs) and whose distance is finite, or throw
// lm::Error with a one-line message. A crash, a sanitizer report or another exception is a finding.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "levelmorph/error.h"
#include "levelmorph/solid.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  (void)lm::isSolidSpec(text);
  try {
    const lm::Solid s = lm::parseSolidSpec(text);
    const std::string d = s.describe();
    try {
      (void)lm::parseSolidSpec(d);
    } catch (const lm::Error&) {
      __builtin_trap();  // a description that is not a spec
    }
    const lm::BBox b = s.bounds();
    if (b.empty() || !std::isfinite(s.distance(b.center()))) __builtin_trap();
  } catch (const lm::Error& e) {
    if (std::strchr(e.what(), '\n')) __builtin_trap();
  }
  return 0;
}
