// Reading a film-cooling case's results: surfaceFieldValue histories, the sampled wall temperatures of the
// test surface, and the effectiveness of eq. 6 from them.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "foam_files.h"
#include "levelmorph/error.h"
#include "levelmorph/film_cooling.h"

namespace lm {

namespace fs = std::filesystem;

std::vector<double> FieldValueTable::column(const std::string& name) const {
  std::vector<double> out;
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end()) return out;
  const size_t c = size_t(it - columns.begin());
  for (const auto& r : rows)
    if (c < r.size()) out.push_back(r[c]);
  return out;
}

FieldValueTable parseFieldValueDat(const std::string& text) {
  FieldValueTable t;
  std::istringstream in(text);
  std::string l;
  while (std::getline(in, l)) {
    if (l.empty()) continue;
    if (l[0] == '#') {
      // The last comment line is the column header: "# Time  areaAverage(T)  ...".
      std::istringstream h(l.substr(1));
      std::vector<std::string> names;
      std::string w;
      while (h >> w) names.push_back(w);
      if (!names.empty() && names[0] == "Time") t.columns = names;
      continue;
    }
    std::istringstream r(l);
    std::vector<double> row;
    std::string w;
    while (r >> w) {
      char* end = nullptr;
      const double v = std::strtod(w.c_str(), &end);
      if (end == w.c_str()) break;
      row.push_back(v);
    }
    if (!row.empty()) t.rows.push_back(row);
  }
  return t;
}

FieldValueTable readFieldValues(const std::string& caseDir, const std::string& name) {
  // One folder per start time (a continued run starts a new one); files in time order, rows appended.
  std::vector<std::pair<double, fs::path>> files;
  std::error_code ec;
  for (const auto& start : fs::directory_iterator(fs::path(caseDir) / "postProcessing" / name, ec)) {
    const double t = std::strtod(start.path().filename().c_str(), nullptr);
    for (const auto& f : fs::directory_iterator(start.path(), ec))
      if (f.path().extension() == ".dat") files.push_back({t, f.path()});
  }
  std::sort(files.begin(), files.end());
  FieldValueTable all;
  for (const auto& [t, f] : files) {
    FieldValueTable one = parseFieldValueDat(foam::readFile(f));
    if (all.columns.empty()) all.columns = one.columns;
    for (auto& r : one.rows)
      if (all.rows.empty() || r[0] > all.rows.back()[0]) all.rows.push_back(std::move(r));
  }
  return all;
}

SurfaceFaces readVtkSurface(const std::string& path, const std::string& fieldName) {
  std::ifstream in(path);
  if (!in) throw Error(path, "cannot read the sampled surface");
  auto bad = [&](const std::string& what) { return Error(path, "not a legacy VTK polydata surface: " + what); };
  std::vector<Vec3> points;
  std::vector<std::vector<long>> polys;
  SurfaceFaces out;
  std::string w;
  while (in >> w) {
    if (w == "POINTS") {
      long n = 0;
      std::string type;
      in >> n >> type;
      if (!in || n < 0) throw bad("POINTS");
      points.resize(size_t(n));
      for (auto& p : points) in >> p.x >> p.y >> p.z;
    } else if (w == "POLYGONS") {
      long n = 0, size = 0;
      in >> n >> size;
      if (!in || n < 0) throw bad("POLYGONS");
      polys.resize(size_t(n));
      for (auto& poly : polys) {
        long k = 0;
        in >> k;
        if (k < 3 || k > 64) throw bad("a polygon of " + std::to_string(k) + " points");
        poly.resize(size_t(k));
        for (auto& i : poly) in >> i;
      }
    } else if (w == fieldName || w == "SCALARS") {
      // "FIELD attributes 1" + "T 1 N float", or "SCALARS T float 1" + "LOOKUP_TABLE default".
      if (w == "SCALARS") {
        std::string name, type, rest;
        in >> name >> type;
        if (name != fieldName) continue;
        std::getline(in, rest);
        in >> rest;
        if (rest == "LOOKUP_TABLE") in >> rest;
      } else {
        long comps = 0, n = 0;
        std::string type;
        in >> comps >> n >> type;
        if (!in || comps != 1) throw bad("field " + fieldName + " is not a scalar");
      }
      out.values.resize(polys.size());
      for (auto& v : out.values) in >> v;
      if (!in) throw bad("too few values of " + fieldName);
      break;
    }
  }
  if (polys.empty() || out.values.size() != polys.size()) throw bad("no faces with " + fieldName);
  for (const auto& poly : polys) {
    // Area and centroid of a planar polygon by a fan of triangles from its first point.
    Vec3 c{}, n{};
    double a = 0;
    for (size_t i = 1; i + 1 < poly.size(); ++i) {
      for (long idx : {poly[0], poly[i], poly[i + 1]})
        if (idx < 0 || size_t(idx) >= points.size()) throw bad("a point index out of range");
      const Vec3 &p0 = points[size_t(poly[0])], &p1 = points[size_t(poly[i])], &p2 = points[size_t(poly[i + 1])];
      const Vec3 cr = cross(p1 - p0, p2 - p0);
      const double ta = 0.5 * length(cr);
      n += cr;
      c += (p0 + p1 + p2) * (ta / 3);
      a += ta;
    }
    out.centres.push_back(a > 0 ? c / a : points[size_t(poly[0])]);
    out.areas.push_back(a);
    out.polygons.emplace_back();
    for (long idx : poly) out.polygons.back().push_back(points[size_t(idx)]);
  }
  return out;
}

EffectivenessProfile effectiveness(const SurfaceFaces& wall, const FilmCoolingPlan& plan, const FilmCoolingOptions& opt,
                                   double binOverD) {
  const double tHot = opt.conditions.crossflowTotalTemperature, tCold = opt.conditions.plenumTotalTemperature;
  const double D = plan.D, len = opt.geometry.testLength;
  const int bins = std::max(1, int(std::ceil(len / binOverD - 1e-9)));
  std::vector<double> latSum(size_t(bins), 0), latArea(size_t(bins), 0), zMin(size_t(bins), 1e300);
  EffectivenessProfile e;
  e.min = 1e300;
  e.max = -1e300;
  double sum = 0;
  auto etaOf = [&](double T) { return (tHot - T) / (tHot - tCold); };
  auto binOf = [&](double x) { return std::clamp(int(std::floor((x - plan.xTrailing) / D / binOverD)), 0, bins - 1); };
  for (size_t i = 0; i < wall.areas.size(); ++i) {
    const double xd = (wall.centres[i].x - plan.xTrailing) / D;
    if (xd < 0 || xd > len) continue;
    const double eta = etaOf(wall.values[i]), a = wall.areas[i];
    sum += eta * a;
    e.area += a;
    e.min = std::min(e.min, eta);
    e.max = std::max(e.max, eta);
    const int b = binOf(wall.centres[i].x);
    latSum[size_t(b)] += eta * a;
    latArea[size_t(b)] += a;
    zMin[size_t(b)] = std::min(zMin[size_t(b)], wall.centres[i].z);
  }
  if (!(e.area > 0)) throw Error("test surface", "no sampled faces between x/D = 0 and " + foam::fmt(len));
  e.areaAverage = sum / e.area;
  // Centreline: the row of faces next to the symmetry plane through the hole (z = 0), per bin.
  std::vector<double> cSum(size_t(bins), 0), cArea(size_t(bins), 0);
  for (size_t i = 0; i < wall.areas.size(); ++i) {
    const double xd = (wall.centres[i].x - plan.xTrailing) / D;
    if (xd < 0 || xd > len) continue;
    const size_t b = size_t(binOf(wall.centres[i].x));
    if (wall.centres[i].z > 1.5 * zMin[b]) continue;
    cSum[b] += etaOf(wall.values[i]) * wall.areas[i];
    cArea[b] += wall.areas[i];
  }
  for (int b = 0; b < bins; ++b) {
    if (!(latArea[size_t(b)] > 0)) continue;
    e.xOverD.push_back((b + 0.5) * binOverD);
    e.lateral.push_back(latSum[size_t(b)] / latArea[size_t(b)]);
    e.centreline.push_back(cArea[size_t(b)] > 0 ? cSum[size_t(b)] / cArea[size_t(b)] : NAN);
  }
  return e;
}

}  // namespace lm
