// Primitive specs: "box:size=0.8,0.4,0.2,at=0.1,0,0,rot=0,0,45,scale=2".
//
// Grammar: <primitive> ':' token (',' token)*. A token holding '=' starts a key ("size=0.8"); a token
// without '=' appends one more value to the previous key ("0.4"). Keys are case-sensitive (a torus has
// both R and r); primitive names are not. Placement: scale first, then rotation (degrees, about x, then
// y, then z), then translation.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "levelmorph/error.h"
#include "levelmorph/solid.h"

namespace lm {

namespace {

struct KeySpec {
  const char* name;
  int minCount, maxCount;  // values allowed; a count strictly between is not (box size: 1 or 3)
  bool required;
};

struct PrimitiveSpec {
  const char* name;
  std::vector<KeySpec> keys;
};

const std::vector<PrimitiveSpec>& primitives() {
  static const std::vector<PrimitiveSpec> p = {
      {"sphere", {{"r", 1, 1, true}}},
      {"box", {{"size", 1, 3, true}}},
      {"cylinder", {{"r", 1, 1, true}, {"h", 1, 1, true}}},
      {"cone", {{"r", 1, 1, true}, {"h", 1, 1, true}}},
      {"torus", {{"R", 1, 1, true}, {"r", 1, 1, true}}},
      {"prism", {{"side", 1, 1, true}, {"h", 1, 1, true}}},
      {"capsule", {{"r", 1, 1, true}, {"h", 1, 1, true}}},
  };
  return p;
}

const KeySpec kPlacement[] = {{"at", 3, 3, false}, {"rot", 3, 3, false}, {"scale", 1, 1, false}};

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

const PrimitiveSpec* findPrimitive(std::string_view name) {
  std::string n = lower(trim(name));
  for (const auto& p : primitives())
    if (n == p.name) return &p;
  return nullptr;
}

std::string keyList(const PrimitiveSpec& p) {
  std::string out;
  for (const auto& k : p.keys) out += std::string(out.empty() ? "" : ", ") + k.name;
  for (const auto& k : kPlacement) out += std::string(", ") + k.name;
  return out;
}

std::string countText(const KeySpec& k) {
  if (k.minCount == k.maxCount) return std::to_string(k.minCount) + (k.minCount == 1 ? " value" : " values");
  return std::to_string(k.minCount) + " or " + std::to_string(k.maxCount) + " values";
}

struct Entry {
  std::string key;
  std::vector<double> values;
};

// The spec as it may appear in a one-line message: control characters (a newline pasted into an
// argument, bytes from a file) written as \xNN.
std::string printable(std::string_view s) {
  std::string out;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      char b[5];
      std::snprintf(b, sizeof b, "\\x%02x", u);
      out += b;
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

bool isSolidSpec(const std::string& text) {
  const size_t colon = text.find(':');
  if (colon == std::string::npos) return false;
  const std::string_view name = std::string_view(text).substr(0, colon);
  if (findPrimitive(name)) return true;
  // "blob:r=1" is a spec with an unknown name, for parseSolidSpec to name as such; read as a file path it
  // gave "unknown mesh format ''". A word, ':', then a key and '=' is no file name anyone types.
  auto isWord = [](std::string_view w) {
    return !w.empty() &&
           std::all_of(w.begin(), w.end(), [](char c) { return std::isalnum((unsigned char)c) || c == '_'; });
  };
  const std::string_view rest = std::string_view(text).substr(colon + 1);
  return isWord(name) && std::isalpha((unsigned char)name[0]) && isWord(rest.substr(0, rest.find('='))) &&
         rest.find('=') != std::string_view::npos;
}

Solid parseSolidSpec(const std::string& spec) {
  const std::string shown = printable(spec);
  auto fail = [&](const std::string& problem) -> void { throw Error(shown, printable(problem)); };
  std::string names;
  for (const auto& p : primitives()) names += std::string(names.empty() ? "" : ", ") + p.name;

  const size_t colon = spec.find(':');
  if (colon == std::string::npos)
    fail("not a primitive spec: expected <primitive>:<key>=<value>,... (e.g. sphere:r=0.5); primitives: " + names);
  const std::string_view primName = trim(std::string_view(spec).substr(0, colon));
  const PrimitiveSpec* prim = findPrimitive(primName);
  if (!prim) fail("unknown primitive '" + std::string(primName) + "' (known: " + names + ")");

  auto findKey = [&](const std::string& key) -> const KeySpec* {
    for (const auto& k : prim->keys)
      if (key == k.name) return &k;
    for (const auto& k : kPlacement)
      if (key == k.name) return &k;
    return nullptr;
  };

  // Tokenise: split on commas; "key=value" opens a key, a bare value extends the previous one.
  std::vector<Entry> entries;
  const std::string_view body = std::string_view(spec).substr(colon + 1);
  if (!trim(body).empty()) {
    size_t pos = 0;
    while (true) {
      size_t comma = body.find(',', pos);
      std::string_view tok =
          trim(body.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos));
      std::string_view valueText = tok;
      if (tok.empty()) {
        fail(entries.empty() ? std::string("empty value before the first key")
                             : "empty value in key '" + entries.back().key + "' (stray comma?)");
      }
      const size_t eq = tok.find('=');
      if (eq != std::string_view::npos) {
        std::string key(trim(tok.substr(0, eq)));
        valueText = trim(tok.substr(eq + 1));
        if (key.empty()) fail("value '" + std::string(tok) + "' has no key name before '='");
        if (!findKey(key)) fail("unknown key '" + key + "' for " + prim->name + " (keys: " + keyList(*prim) + ")");
        for (const auto& e : entries)
          if (e.key == key) fail("key '" + key + "' is given twice");
        entries.push_back({key, {}});
        if (valueText.empty()) fail("key '" + key + "' has no value");
      } else if (entries.empty()) {
        fail("value '" + std::string(tok) + "' has no key (write key=value, e.g. " + prim->keys[0].name + "=" +
             std::string(tok) + ")");
      }
      Entry& e = entries.back();
      std::string_view num = valueText;
      if (num.size() > 1 && num.front() == '+') num.remove_prefix(1);
      double v = 0;
      auto res = std::from_chars(num.data(), num.data() + num.size(), v);
      if (res.ec != std::errc() || res.ptr != num.data() + num.size() || !std::isfinite(v))
        fail("key '" + e.key + "': '" + std::string(valueText) + "' is not a finite number");
      e.values.push_back(v);
      if (comma == std::string_view::npos) break;
      pos = comma + 1;
    }
  }

  auto get = [&](const char* key) -> const Entry* {
    for (const auto& e : entries)
      if (e.key == key) return &e;
    return nullptr;
  };
  for (const auto& e : entries) {
    const KeySpec* k = findKey(e.key);
    const int n = int(e.values.size());
    const bool ok = k->minCount == k->maxCount ? n == k->minCount : (n == k->minCount || n == k->maxCount);
    if (!ok) fail("key '" + e.key + "' takes " + countText(*k) + ", got " + std::to_string(n));
  }
  for (const auto& k : prim->keys)
    if (k.required && !get(k.name)) fail(std::string("missing required key '") + k.name + "' for " + prim->name);

  auto one = [&](const char* key) { return get(key)->values[0]; };
  const std::string name = prim->name;
  try {
    Solid s = [&] {
      if (name == "sphere") return Solid::sphere(one("r"));
      if (name == "box") {
        const auto& v = get("size")->values;
        return v.size() == 1 ? Solid::cube(v[0]) : Solid::box({v[0], v[1], v[2]});
      }
      if (name == "cylinder") return Solid::cylinder(one("r"), one("h"));
      if (name == "cone") return Solid::cone(one("r"), one("h"));
      if (name == "torus") return Solid::torus(one("R"), one("r"));
      if (name == "prism") return Solid::prism(one("side"), one("h"));
      return Solid::capsule(one("r"), one("h"));
    }();
    Similarity xf;
    if (const Entry* e = get("scale")) {
      if (!(e->values[0] > 0)) fail("key 'scale' must be a positive number");
      xf = xf.then(Similarity::scaling(e->values[0]));
    }
    if (const Entry* e = get("rot")) xf = xf.then(Similarity::rotationDeg({e->values[0], e->values[1], e->values[2]}));
    if (const Entry* e = get("at")) xf = xf.then(Similarity::translation({e->values[0], e->values[1], e->values[2]}));
    return s.transformed(xf);
  } catch (const Error& e) {
    if (e.source() == shown) throw;
    fail(e.problem());
  }
  return Solid::sphere(1);  // unreachable
}

}  // namespace lm
