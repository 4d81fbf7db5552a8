// The film-cooling part of a design run's report (the seed's figures 18-19): eta on the test surface of
// chosen shapes as contour pictures, and the laterally averaged and centreline eta(x/D) of others. Read
// from each evaluation's case folder: eta_profile.csv, levelmorph_case.json and the sampled test surface.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "levelmorph/error.h"
#include "levelmorph/film_cooling.h"
#include "report_sections.h"
#include "report_svg.h"

namespace lm {

namespace fs = std::filesystem;
using namespace svg;

namespace {

struct Profile {
  std::vector<double> x, lateral, centreline;
};

Profile readProfile(const fs::path& csv) {
  Profile p;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    double a, b, c;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf", &a, &b, &c) == 3) {
      p.x.push_back(a);
      p.lateral.push_back(b);
      p.centreline.push_back(c);
    }
  }
  return p;
}

// The latest sampled test surface of a case folder; empty when there is none.
std::string latestSurface(const fs::path& caseDir) {
  std::string best;
  double bestTime = -1;
  std::error_code ec;
  for (const auto& t : fs::directory_iterator(caseDir / "postProcessing/wallSurface", ec)) {
    const double time = std::strtod(t.path().filename().c_str(), nullptr);
    const fs::path f = t.path() / "testSurface.vtk";
    if (time > bestTime && fs::exists(f, ec)) {
      bestTime = time;
      best = f.string();
    }
  }
  return best;
}

// A perceptually ordered colour map (viridis, five stops interpolated), t in [0, 1].
std::string colour(double t) {
  static const double stops[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 4;
  const int i = std::min(3, int(t));
  const double f = t - i;
  char b[16];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", int(stops[i][0] + f * (stops[i + 1][0] - stops[i][0])),
                int(stops[i][1] + f * (stops[i + 1][1] - stops[i][1])),
                int(stops[i][2] + f * (stops[i + 1][2] - stops[i][2])));
  return b;
}

// eta on the test surface seen from above, mirrored about the hole's centre plane to show one pitch.
std::string contourSvg(const SurfaceFaces& s, double xTrailing, double D, double halfPitch, double tHot, double tCold,
                       double etaMax) {
  const double xLen = 15.5, pxPerD = 38, w = xLen * pxPerD, h = 2 * halfPitch / D * pxPerD;
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << px(w + 70) << "\" height=\"" << px(h + 30)
    << "\" font-family=\"sans-serif\" font-size=\"10\">\n<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>\n";
  for (size_t f = 0; f < s.polygons.size(); ++f) {
    const double eta = (tHot - s.values[f]) / (tHot - tCold);
    for (double mirror : {1.0, -1.0}) {
      std::string pts;
      for (const Vec3& p : s.polygons[f]) {
        const double X = (p.x - xTrailing) / D * pxPerD, Y = h / 2 - mirror * p.z / D * pxPerD;
        pts += (pts.empty() ? "" : " ") + px(X) + "," + px(Y);
      }
      const std::string c = colour(eta / etaMax);  // stroked in its own colour: no hairline seams between faces
      o << "<polygon points=\"" << pts << "\" fill=\"" << c << "\" stroke=\"" << c << "\" stroke-width=\"0.6\"/>\n";
    }
  }
  for (int x = 0; x <= 15; x += 5)
    o << "<text x=\"" << px(x * pxPerD) << "\" y=\"" << px(h + 12) << "\">x/D = " << x << "</text>\n";
  for (int i = 0; i <= 10; ++i)
    o << "<rect x=\"" << px(w + 10) << "\" y=\"" << px(h - (i + 1) * h / 11) << "\" width=\"14\" height=\""
      << px(h / 11 + 0.5) << "\" fill=\"" << colour(i / 10.0) << "\"/>\n";
  o << "<text x=\"" << px(w + 28) << "\" y=\"" << px(h) << "\">0</text><text x=\"" << px(w + 28) << "\" y=\"10\">"
    << num(etaMax, 2) << "</text><text x=\"" << px(w + 10) << "\" y=\"" << px(h + 24) << "\">eta</text>\n</svg>\n";
  return o.str();
}

}  // namespace

std::string filmCoolingSection(const std::vector<ReportShape>& curves, const std::vector<ReportShape>& contours) {
  std::ostringstream html;
  // --- eta(x/D) curves of the parents and the best shapes ---
  Range xr, yr;
  std::vector<std::pair<std::string, Profile>> profiles;
  for (const auto& c : curves) {
    if (!c.shape || c.shape->workDir.empty()) continue;
    Profile p = readProfile(fs::path(c.shape->workDir) / "eta_profile.csv");
    if (p.x.empty()) continue;
    for (size_t i = 0; i < p.x.size(); ++i) {
      xr.add(p.x[i]);
      yr.add(p.lateral[i]);
      yr.add(p.centreline[i]);
    }
    profiles.push_back({c.label, std::move(p)});
  }
  if (profiles.empty()) return "";
  html << "<h2>Film cooling: effectiveness along the test surface</h2>\n<p>Laterally averaged (solid) and "
          "centreline (dashed) adiabatic effectiveness &eta; (eq. 6) against x/D from the round exit's trailing "
          "edge.</p>\n";
  Plot plot("eta_profiles", "eta against x/D", "x/D", "eta", xr, yr, 760, 380);
  for (size_t k = 0; k < profiles.size(); ++k) {
    const auto& [label, p] = profiles[k];
    std::vector<std::pair<double, double>> lat, cen;
    for (size_t i = 0; i < p.x.size(); ++i) {
      lat.push_back({p.x[i], p.lateral[i]});
      if (std::isfinite(p.centreline[i])) cen.push_back({p.x[i], p.centreline[i]});
    }
    const char* c = kPalette[k % 8];
    plot.line(lat, c, "", 1.8, false, false);
    plot.line(cen, c, "6,3", 1.2, false, false);
    plot.legend(label, c, "");
  }
  html << plot.svg();

  // --- contour pictures (figure 19) ---
  bool heading = false;
  for (const auto& c : contours) {
    if (!c.shape || c.shape->workDir.empty()) continue;
    const fs::path dir(c.shape->workDir);
    const std::string vtk = latestSurface(dir);
    if (vtk.empty()) continue;
    try {
      std::ifstream in(dir / "levelmorph_case.json");
      const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
      if (j.is_discarded() || !j.contains("geometry")) continue;
      const auto& g = j["geometry"];
      const auto& cond = j["conditions"];
      const SurfaceFaces s = readVtkSurface(vtk, "T");
      if (!heading) {
        html << "<h2>Film cooling: effectiveness on the test surface</h2>\n<p>&eta; seen from above, flow left to "
                "right, mirrored about the hole's centre plane to one pitch.</p>\n";
        heading = true;
      }
      html << "<figure><figcaption>" << esc(c.label) << "</figcaption>\n"
           << contourSvg(s, g.value("x_trailing_edge", 0.0), g.value("diameter", 1e-3), g.value("half_pitch", 1.5e-3),
                         cond.value("crossflow_total_temperature", 1600.0),
                         cond.value("plenum_total_temperature", 700.0), 0.6)
           << "</figure>\n";
    } catch (const Error&) {
      continue;  // a picture that cannot be drawn is left out, not fatal to the report
    }
  }
  return html.str();
}

}  // namespace lm
