// libFuzzer entry point for the OBJ parser: any input must either parse or throw lm::Error with a
// one-line message; anything else (crash, sanitizer report, other exception) is a finding.
#include <cstdint>
#include <cstring>

#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    lm::TriMesh m = lm::parseObj(reinterpret_cast<const char*>(data), size, "fuzz.obj");
    for (const auto& t : m.triangles)
      for (int32_t i : t)
        if (i < 0 || size_t(i) >= m.vertices.size()) __builtin_trap();  // readers must yield valid indices
  } catch (const lm::Error& e) {
    if (std::strchr(e.what(), '\n')) __builtin_trap();
  }
  return 0;
}
