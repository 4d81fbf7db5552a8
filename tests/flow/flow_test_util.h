// Helpers for the flow tests: shapes made by levelmorph itself, a small OpenFOAM dictionary reader.
#pragma once
#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/openfoam.h"
#include "levelmorph/rasterise.h"
#include "levelmorph/solid.h"
#include "test_support.h"

namespace lm::test {

// The real pipeline: a primitive spec rasterised and extracted by levelmorph, written as binary STL.
inline std::string levelmorphStl(const std::string& spec, int res, const std::string& path) {
  LatticeOptions lo;
  lo.resolution = res;
  writeStl(path, extractSurface(rasterise(parseSolidSpec(spec), lo)));
  return path;
}

// A laminar case of a few thousand cells that runs in seconds: for the tests of the pipeline, not of Cd.
inline OpenFoamOptions tinyCase(double timeoutSeconds) {
  OpenFoamOptions o;
  o.laminar = true;
  o.re = 50;
  o.domain = {2, 4, 1.5};
  o.surfaceLevel = 2;
  o.wakeLevel = 1;
  o.layers = 1;
  o.iterations = 60;
  o.averageWindow = 20;
  o.doubleIfNotConverged = false;
  o.timeoutSeconds = timeoutSeconds;
  return o;
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// An OpenFOAM dictionary read back into "a/b/c" -> "value tokens" (comments stripped; sub-dictionaries
// nest with '/'; lists kept as text). Fails the test on unbalanced braces or a missing ';'.
inline std::map<std::string, std::string> readFoamDict(const std::string& text) {
  std::string t;
  for (size_t i = 0; i < text.size(); ++i) {  // strip comments (not inside quotes)
    if (text[i] == '/' && i + 1 < text.size() && text[i + 1] == '/') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (text[i] == '/' && i + 1 < text.size() && text[i + 1] == '*') {
      i += 2;
      while (i + 1 < text.size() && !(text[i] == '*' && text[i + 1] == '/')) ++i;
      ++i;
    } else {
      t += text[i];
    }
  }
  std::map<std::string, std::string> out;
  std::vector<std::string> scope;
  size_t i = 0;
  auto skip = [&] {
    while (i < t.size() && std::isspace(static_cast<unsigned char>(t[i]))) ++i;
  };
  while (true) {
    skip();
    if (i >= t.size()) break;
    if (t[i] == '}') {
      EXPECT_FALSE(scope.empty()) << "unbalanced '}'";
      if (!scope.empty()) scope.pop_back();
      ++i;
      continue;
    }
    // A key: a word or a quoted pattern.
    std::string key;
    if (t[i] == '"') {
      size_t e = t.find('"', i + 1);
      key = t.substr(i, e - i + 1);
      i = e + 1;
    } else {
      // "div(phi,U)" is one key; a '(' right after a key starts its value ("vertices(").
      while (i < t.size() && !std::isspace(static_cast<unsigned char>(t[i])) && t[i] != '{' && t[i] != ';' &&
             !(t[i] == '(' && key.empty()))
        key += t[i++];
    }
    skip();
    std::string path;
    for (const auto& s : scope) path += s + "/";
    path += key;
    if (i < t.size() && t[i] == '{') {
      scope.push_back(key);
      out[path] = "{";
      ++i;
      continue;
    }
    // A value up to the ';' at bracket depth 0 (lists may hold sub-dictionaries).
    std::string value;
    int depth = 0;
    while (i < t.size() && !(t[i] == ';' && depth == 0)) {
      if (t[i] == '(' || t[i] == '{') ++depth;
      if (t[i] == ')' || t[i] == '}') --depth;
      value += t[i++];
    }
    EXPECT_LT(i, t.size()) << "no ';' after " << path;
    ++i;
    while (!value.empty() && std::isspace(static_cast<unsigned char>(value.back()))) value.pop_back();
    out[path] = value;
  }
  EXPECT_TRUE(scope.empty()) << "unbalanced '{'";
  return out;
}

// m.at(k) that names a missing key.
inline std::string at(const std::map<std::string, std::string>& m, const std::string& k) {
  const auto it = m.find(k);
  if (it == m.end()) {
    ADD_FAILURE() << "no entry " << k;
    return "";
  }
  return it->second;
}

inline std::map<std::string, std::string> readFoamFile(const std::string& path) {
  EXPECT_TRUE(std::filesystem::exists(path)) << path;
  return readFoamDict(slurp(path));
}

}  // namespace lm::test
