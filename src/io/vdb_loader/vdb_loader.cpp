// writeVdb / readVdb through the levelmorph_vdb module. Linking OpenVDB (with TBB, Boost and its
// codecs) into a program costs about 65 ms at every start, a seventh of the 25-frame morph at N = 100,
// while most commands never touch a .vdb file; so OpenVDB lives in a module opened on first use.
#include <dlfcn.h>

#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

#include "../vdb/vdb_module.h"
#include "levelmorph/error.h"
#include "levelmorph/vdb_io.h"

namespace lm {

namespace {

// Where to look: $LEVELMORPH_VDB_MODULE, the build's own module, and the folder this code was loaded
// from (an installed program or Python module next to its levelmorph_vdb.so).
std::vector<std::string> candidatePaths() {
  std::vector<std::string> paths;
  if (const char* env = std::getenv("LEVELMORPH_VDB_MODULE"); env && *env) return {env};
  paths.emplace_back(LM_VDB_MODULE_PATH);
  Dl_info self{};
  if (dladdr(reinterpret_cast<void*>(&candidatePaths), &self) && self.dli_fname) {
    std::string dir = self.dli_fname;
    dir = dir.substr(0, dir.find_last_of('/') + 1);
    paths.push_back(dir + "levelmorph_vdb.so");
  }
  return paths;
}

const detail::VdbModuleApi& loadModule() {
  std::string tried;
  for (const std::string& path : candidatePaths()) {
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      tried += (tried.empty() ? "" : "; ") + std::string(why ? why : path);
      continue;
    }
    using Entry = const detail::VdbModuleApi* (*)();
    const auto entry = reinterpret_cast<Entry>(dlsym(handle, detail::kVdbModuleEntry));
    const detail::VdbModuleApi* api = entry ? entry() : nullptr;
    if (api && api->version == detail::kVdbModuleVersion) return *api;
    tried += (tried.empty() ? "" : "; ") + path + ": not a levelmorph_vdb module of this build";
    dlclose(handle);
  }
  throw Error("OpenVDB", "cannot load the .vdb support module (" + tried +
                             "); rebuild levelmorph, or set LEVELMORPH_VDB_MODULE to levelmorph_vdb.so");
}

const detail::VdbModuleApi& module() {
  // Loaded once; a failure is remembered and reported again on every use.
  static std::once_flag once;
  static const detail::VdbModuleApi* api = nullptr;
  static std::string failure;
  std::call_once(once, [] {
    try {
      api = &loadModule();
    } catch (const Error& e) {
      failure = e.problem();
    }
  });
  if (!api) throw Error("OpenVDB", failure);
  return *api;
}

}  // namespace

void writeVdb(const std::string& path, const SdfGrid& grid, const std::string& gridName) {
  detail::VdbFailure f;
  if (!module().write(path, grid, gridName, &f)) throw Error(f.source, f.problem);
}

SdfGrid readVdb(const std::string& path, const std::string& gridName) {
  detail::VdbFailure f;
  SdfGrid g;
  if (!module().read(path, gridName, &g, &f)) throw Error(f.source, f.problem);
  return g;
}

}  // namespace lm
