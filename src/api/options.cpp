// Typed access to an operation's option table (src/api/options.h), and the lattice options several
// operations share.
#include "options.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "levelmorph/api.h"
#include "levelmorph/error.h"

namespace lm::api {

// --- option value access ---

const OptionValue* find(const Options& o, const char* name) {
  auto it = o.find(name);
  return it == o.end() ? nullptr : &it->second;
}

double number(const Options& o, std::string_view op, const char* name, double def) {
  const OptionValue* v = find(o, name);
  if (!v) return def;
  if (auto* d = std::get_if<double>(v)) {
    if (!std::isfinite(*d)) throw Error(std::string(op), std::string("option '") + name + "' must be finite");
    return *d;
  }
  throw Error(std::string(op), std::string("option '") + name + "' must be a number");
}

long integer(const Options& o, std::string_view op, const char* name, long def, long lo, long hi) {
  const OptionValue* v = find(o, name);
  if (!v) return def;
  const double d = number(o, op, name, 0);
  if (d != std::floor(d) || d < double(lo) || d > double(hi))
    throw Error(std::string(op), std::string("option '") + name + "' must be an integer in [" + std::to_string(lo) +
                                     ", " + std::to_string(hi) + "], got " + nlohmann::json(d).dump());
  return long(d);
}

bool boolean(const Options& o, std::string_view op, const char* name, bool def) {
  const OptionValue* v = find(o, name);
  if (!v) return def;
  if (auto* b = std::get_if<bool>(v)) return *b;
  throw Error(std::string(op), std::string("option '") + name + "' must be a boolean");
}

std::string string(const Options& o, std::string_view op, const char* name, const std::string& def) {
  const OptionValue* v = find(o, name);
  if (!v) return def;
  if (auto* s = std::get_if<std::string>(v)) return *s;
  throw Error(std::string(op), std::string("option '") + name + "' must be a string");
}

std::string choice(const Options& o, std::string_view op, const char* name, const std::string& def,
                   std::initializer_list<const char*> allowed) {
  const std::string s = string(o, op, name, def);
  std::string list;
  for (const char* a : allowed) {
    if (s == a) return s;
    list += (list.empty() ? "\"" : ", \"") + std::string(a) + "\"";
  }
  throw Error(std::string(op), std::string("option '") + name + "' is \"" + s + "\"; use " + list);
}

LatticeOptions latticeOptions(const Options& opts, std::string_view op) {
  LatticeOptions l;
  if (find(opts, "voxel") && find(opts, "res")) throw Error(std::string(op), "give either 'res' or 'voxel', not both");
  l.resolution = int(integer(opts, op, "res", kDefaultResolution, 2, 1 << 20));
  l.voxel = number(opts, op, "voxel", 0);
  if (find(opts, "voxel") && !(l.voxel > 0)) throw Error(std::string(op), "option 'voxel' must be positive");
  l.bandwidth = float(number(opts, op, "band", kDefaultBandwidth));
  if (!(l.bandwidth >= 1 && l.bandwidth <= 64)) throw Error(std::string(op), "option 'band' must be in [1, 64]");
  if (const OptionValue* v = find(opts, "anchor")) {  // only the operations that list it get here
    auto* a = std::get_if<std::vector<double>>(v);
    if (!a || a->size() != 3) throw Error(std::string(op), "option 'anchor' must be a point {x, y, z}");
    l.anchor = Vec3{(*a)[0], (*a)[1], (*a)[2]};  // finiteness: SdfGrid::covering's check, named 'anchor'
  }
  return l;
}

}  // namespace lm::api
