// The interface between lm_vdb (src/io/vdb_loader/, linked into every program) and the levelmorph_vdb
// module (src/io/vdb/, which alone links OpenVDB and is opened on first use). Internal.
#pragma once
#include <string>

#include "levelmorph/sdf_grid.h"

namespace lm::detail {

// Why a call failed, as lm::Error's two parts: errors cross the module boundary as values, and the
// loader throws them again on its side.
struct VdbFailure {
  std::string source, problem;
};

struct VdbModuleApi {
  int version;
  bool (*write)(const std::string& path, const SdfGrid& grid, const std::string& gridName, VdbFailure* failure);
  bool (*read)(const std::string& path, const std::string& gridName, SdfGrid* out, VdbFailure* failure);
};

// Bumped whenever VdbModuleApi or SdfGrid's layout changes, so that a stale module is refused.
constexpr int kVdbModuleVersion = 1;

// The module's one exported symbol.
constexpr const char* kVdbModuleEntry = "levelmorph_vdb_module";

}  // namespace lm::detail
