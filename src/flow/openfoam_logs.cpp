// Parsers for OpenFOAM's logs and outputs: checkMesh, snappyHexMesh, simpleFoam, forceCoeffs, boundary, sets.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "levelmorph/openfoam.h"

namespace lm {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string l;
  while (std::getline(in, l)) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    out.push_back(l);
  }
  return out;
}

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

// strtod that also reads OpenFOAM's "nan" / "-nan" / "inf".
bool toDouble(const std::string& s, double& v) {
  const char* p = s.c_str();
  char* end = nullptr;
  v = std::strtod(p, &end);
  return end != p;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

CheckMeshReport parseCheckMesh(const std::string& log) {
  CheckMeshReport r;
  static const std::regex count(R"(^\s*(cells|faces|points):\s+(\d+))");
  static const std::regex failed(R"(Failed\s+(\d+)\s+mesh checks)");
  static const std::regex nonOrtho(R"(Mesh non-orthogonality Max:\s*([-+0-9.eE]+))");
  static const std::regex skew(R"(Max skewness\s*=\s*([-+0-9.eE]+))");
  static const std::regex aspect(R"(Max aspect ratio\s*=\s*([-+0-9.eE]+))");
  bool inStats = false;
  for (const std::string& l : lines(log)) {
    std::smatch m;
    if (l.find("Mesh stats") != std::string::npos) inStats = true;
    if (inStats && std::regex_search(l, m, count)) {
      const long v = std::atol(m[2].str().c_str());
      if (m[1] == "cells")
        r.cells = v, inStats = false;  // "cells:" ends the block we need
      else if (m[1] == "faces")
        r.faces = v;
      else
        r.points = v;
    }
    if (std::regex_search(l, m, failed)) r.failedChecks = std::atoi(m[1].str().c_str());
    if (l.find("Mesh OK.") != std::string::npos) r.ok = true;
    if (std::regex_search(l, m, nonOrtho)) toDouble(m[1], r.maxNonOrtho);
    if (std::regex_search(l, m, skew)) toDouble(m[1], r.maxSkewness);
    if (std::regex_search(l, m, aspect)) toDouble(m[1], r.maxAspectRatio);
    if (l.find("***") != std::string::npos) r.errors.push_back(trim(l));
    if (trim(l) == "End") r.parsed = true;
  }
  if (r.failedChecks > 0) r.ok = false;
  return r;
}

SnappyReport parseSnappyLog(const std::string& log) {
  SnappyReport r;
  static const std::regex meshCells(R"((Layer|Snapped|Refined) mesh\s*:\s*cells:(\d+))");
  static const std::regex extruding(R"(Extruding\s+(\d+)\s+out of\s+(\d+)\s+faces\s+\(([-+0-9.eE]+)%\))");
  const std::vector<std::string> ls = lines(log);
  long snapped = 0, layered = 0, refined = 0;
  for (size_t i = 0; i < ls.size(); ++i) {
    const std::string& l = ls[i];
    std::smatch m;
    if (std::regex_search(l, m, meshCells)) {
      const long v = std::atol(m[2].str().c_str());
      (m[1] == "Layer" ? layered : (m[1] == "Snapped" ? snapped : refined)) = v;
    }
    if (std::regex_search(l, m, extruding)) toDouble(m[3], r.extrudedPercent);
    if (l.find("Finished meshing") != std::string::npos) r.finished = true;
    // The layer summary table:
    //   patch faces    layers   overall thickness
    //                          [m]       [%]
    //   ----- -----    ------   ---       ---
    //   body  744      3        0.079     100
    if (l.rfind("patch", 0) == 0 && l.find("layers") != std::string::npos && l.find("faces") != std::string::npos) {
      r.layerPatches.clear();
      size_t j = i + 1;
      while (j < ls.size() && ls[j].find("---") == std::string::npos) ++j;
      for (++j; j < ls.size(); ++j) {
        std::istringstream in(ls[j]);
        LayerPatch p;
        double metres = 0;
        if (!(in >> p.patch >> p.faces >> p.layers >> metres >> p.thicknessPercent)) break;
        r.layerPatches.push_back(p);
      }
    }
  }
  r.cells = layered ? layered : (snapped ? snapped : refined);
  return r;
}

double layerCoverage(const SnappyReport& r, int requestedLayers) {
  if (requestedLayers <= 0 || r.layerPatches.empty()) return -1;
  double w = 0, s = 0;
  for (const LayerPatch& p : r.layerPatches) {
    w += double(p.faces);
    s += double(p.faces) * std::min(p.layers / requestedLayers, 1.0);
  }
  return w > 0 ? s / w : -1;
}

SolverReport parseSolverLog(const std::string& log) {
  SolverReport r;
  static const std::regex timeLine(R"(^Time = ([-+0-9.eE]+)\s*$)");
  static const std::regex residual(R"(Solving for (\w+), Initial residual = ([^,]+), Final residual = ([^,]+),)");
  std::map<std::string, double> current;
  std::vector<std::string> order;
  for (const std::string& l : lines(log)) {
    std::smatch m;
    if (std::regex_search(l, m, timeLine)) {
      double t = 0;
      toDouble(m[1], t);
      r.lastIteration = int(std::lround(t));
      current.clear();
      order.clear();
      continue;
    }
    if (std::regex_search(l, m, residual)) {
      double v = 0;
      const std::string f = m[1];
      const std::string text = trim(m[2]);
      if (!toDouble(text, v) || !std::isfinite(v) || text.find("nan") != std::string::npos) {
        r.nan = true;
        v = NAN;
      }
      double fin = 0;
      if (!toDouble(trim(m[3]), fin) || !std::isfinite(fin)) r.nan = true;
      if (!current.count(f)) order.push_back(f);
      if (!current.count(f)) current[f] = v;  // the first solve of a field in an iteration (p twice with correctors)
    }
    if (l.find("Floating point exception") != std::string::npos || l.find("sigFpe") != std::string::npos)
      r.floatingPointException = true;
    if (trim(l) == "End") r.finished = true;
  }
  r.lastResiduals.clear();
  r.maxInitialResidual = 0;
  for (const std::string& f : order) {
    r.lastResiduals.push_back({f, current[f]});
    if (std::isnan(current[f]))
      r.maxInitialResidual = NAN;
    else if (!std::isnan(r.maxInitialResidual))
      r.maxInitialResidual = std::max(r.maxInitialResidual, current[f]);
  }
  return r;
}

std::vector<double> CoefficientTable::column(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end()) return {};
  const size_t c = size_t(it - columns.begin());
  std::vector<double> v;
  for (const auto& row : rows)
    if (c < row.size()) v.push_back(row[c]);
  return v;
}

CoefficientTable parseCoefficientDat(const std::string& text) {
  CoefficientTable t;
  for (const std::string& l : lines(text)) {
    if (l.empty()) continue;
    if (l[0] == '#') {
      // The last comment line that starts with "# Time" names the columns (tab separated: "Cd(f)" etc.).
      std::istringstream in(l.substr(1));
      std::string first;
      in >> first;
      if (first == "Time") {
        t.columns = {"Time"};
        std::string c;
        while (in >> c) t.columns.push_back(c);
      }
      continue;
    }
    std::istringstream in(l);
    std::vector<double> row;
    std::string tok;
    while (in >> tok) {
      double v = 0;
      if (!toDouble(tok, v)) v = NAN;
      row.push_back(v);
    }
    if (!row.empty()) t.rows.push_back(std::move(row));
  }
  return t;
}

CoefficientTable readForceCoeffs(const std::string& caseDir) {
  CoefficientTable all;
  const fs::path root = fs::path(caseDir) / "postProcessing" / "forceCoeffs";
  std::error_code ec;
  if (!fs::is_directory(root, ec)) return all;
  std::vector<std::pair<double, fs::path>> starts;
  for (const auto& e : fs::directory_iterator(root, ec)) {
    double t = 0;
    if (e.is_directory() && toDouble(e.path().filename().string(), t)) starts.push_back({t, e.path()});
  }
  std::sort(starts.begin(), starts.end());
  for (const auto& [t, dir] : starts) {
    // coefficient.dat, or coefficient_<n>.dat when a restart found the old one.
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.path().filename().string().rfind("coefficient", 0) == 0) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      CoefficientTable part = parseCoefficientDat(readFile(f));
      if (all.columns.empty()) all.columns = part.columns;
      for (auto& row : part.rows) {
        // A restart may repeat times already read: keep the newest values.
        while (!all.rows.empty() && !row.empty() && !all.rows.back().empty() && all.rows.back()[0] >= row[0])
          all.rows.pop_back();
        all.rows.push_back(std::move(row));
      }
    }
  }
  return all;
}

double WindowCriterion::allowance(double mean) const { return std::max(relative * std::fabs(mean), absolute); }

WindowCriterion dragCriterion(const OpenFoamOptions& opt) {
  WindowCriterion c;
  c.window = opt.averageWindow;
  c.relative = opt.cdTolerance;
  c.drift = opt.cdDrift;
  return c;
}

size_t firstConvergedCount(const std::vector<JudgedHistory>& histories, int floor) {
  if (histories.empty()) return 0;
  size_t shortest = histories[0].values->size(), w = 1;
  for (const JudgedHistory& h : histories) {
    shortest = std::min(shortest, h.values->size());
    w = std::max(w, size_t(std::max(h.criterion.window, 1)));
  }
  for (size_t n = std::max(size_t(std::max(floor, 1)), w); n <= shortest; ++n) {
    bool all = true;
    for (const JudgedHistory& h : histories) {
      // The criterion reads only the last window of the first n values (n >= w), so only they are copied:
      // O(N w) over a history, not O(N^2).
      const size_t hw = size_t(std::max(h.criterion.window, 1));
      const std::vector<double> head(h.values->begin() + std::ptrdiff_t(n - hw), h.values->begin() + std::ptrdiff_t(n));
      if (!windowStatistics(head, h.criterion).converged) {
        all = false;
        break;
      }
    }
    if (all) return n;
  }
  return 0;
}

WindowStatistics windowStatistics(const std::vector<double>& history, const WindowCriterion& c) {
  WindowStatistics s;
  if (history.empty()) return s;
  const size_t window = size_t(std::max(c.window, 1));
  const size_t n = std::min(history.size(), window);
  const size_t first = history.size() - n, half = first + n / 2;
  s.min = s.max = history[first];
  double sum = 0, firstHalf = 0;
  for (size_t i = first; i < history.size(); ++i) {
    if (!std::isfinite(history[i])) s.finite = false;
    s.min = std::min(s.min, history[i]);
    s.max = std::max(s.max, history[i]);
    sum += history[i];
    if (i < half) firstHalf += history[i];
  }
  s.samples = int(n);
  s.mean = sum / double(n);
  if (n >= 2) s.drift = std::fabs((sum - firstHalf) / double(n - n / 2) - firstHalf / double(n / 2));
  double var = 0;
  for (size_t i = first; i < history.size(); ++i) var += (history[i] - s.mean) * (history[i] - s.mean);
  s.stddev = std::sqrt(var / double(n));
  const double allowance = c.allowance(s.mean);
  s.converged = s.finite && n >= window && allowance > 0 && s.max - s.min <= c.swing * allowance &&
                s.drift <= c.drift * allowance;
  return s;
}

std::vector<std::pair<std::string, long>> parseBoundary(const std::string& text) {
  // Entries look like: name { type patch; nFaces 144; startFace 52323; }
  std::vector<std::pair<std::string, long>> out;
  static const std::regex entry(R"((\w[\w.:\-]*)\s*\{[^{}]*?nFaces\s+(\d+)\s*;)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), entry); it != std::sregex_iterator(); ++it)
    out.push_back({(*it)[1], std::atol((*it)[2].str().c_str())});
  return out;
}

double wallDisturbance(const std::string& caseDir) {
  const fs::path root = fs::path(caseDir) / "postProcessing" / "wallSamples";
  std::error_code ec;
  if (!fs::is_directory(root, ec)) return -1;
  double latest = -1;
  fs::path dir;
  for (const auto& e : fs::directory_iterator(root, ec)) {
    double t = 0;
    if (e.is_directory() && toDouble(e.path().filename().string(), t) && t > latest) latest = t, dir = e.path();
  }
  if (dir.empty()) return -1;
  double deficit = -1;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() != ".xy") continue;
    for (const std::string& l : lines(readFile(e.path()))) {
      std::istringstream in(l);
      std::vector<double> v;
      double x;
      while (in >> x) v.push_back(x);
      if (v.size() < 6) continue;  // x y z Ux Uy Uz
      const size_t n = v.size();
      const double ux = v[n - 3] - 1.0, uy = v[n - 2], uz = v[n - 1];  // U_inf = (1 0 0)
      deficit = std::max(deficit, std::sqrt(ux * ux + uy * uy + uz * uz));
    }
  }
  return deficit;
}

}  // namespace lm
