// Internal to the design layer: hand-written SVG plots for the HTML report (report.cpp and its sections).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace lm::svg {

inline const char* const kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                       "#9467bd", "#8c564b", "#e377c2", "#17becf"};
inline const char* const kDashes[] = {"", "7,4", "2,3", "9,3,2,3", "4,2", "12,4", "1,2", "6,2,1,2"};

inline std::string num(double v, int prec = 4) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", prec, v);
  return b;
}

inline std::string px(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

inline std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '&':
        o += "&amp;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

// "Nice" tick values covering [lo, hi].
inline std::vector<double> ticks(double lo, double hi, int target = 5) {
  std::vector<double> t;
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / target, mag = std::pow(10, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step)
    t.push_back(std::fabs(v) < 1e-12 * step ? 0 : v);
  return t;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  bool empty() const { return lo > hi; }
  void pad() {
    if (empty()) {
      lo = 0;
      hi = 1;
    } else if (hi - lo < 1e-12 * std::max(1.0, std::fabs(hi))) {
      const double d = std::max(1e-6, std::fabs(hi) * 0.05);
      lo -= d;
      hi += d;
    } else {
      const double d = 0.05 * (hi - lo);
      lo -= d;
      hi += d;
    }
  }
};

// A plot frame with axes; data coordinates map into it.
class Plot {
 public:
  Plot(std::string id, std::string title, std::string xl, std::string yl, Range x, Range y, int w = 640, int h = 380)
      : id_(std::move(id)),
        title_(std::move(title)),
        xl_(std::move(xl)),
        yl_(std::move(yl)),
        x_(x),
        y_(y),
        w_(w),
        h_(h) {
    x_.pad();
    y_.pad();
  }
  void rightAxis(const std::string& label, Range r, const std::string& color) {
    r.pad();
    y2_ = r;
    y2l_ = label;
    y2c_ = color;
    hasY2_ = true;
  }
  double X(double v) const { return l_ + (v - x_.lo) / (x_.hi - x_.lo) * (w_ - l_ - r_); }
  double Y(double v) const { return h_ - b_ - (v - y_.lo) / (y_.hi - y_.lo) * (h_ - t_ - b_); }
  double Y2(double v) const { return h_ - b_ - (v - y2_.lo) / (y2_.hi - y2_.lo) * (h_ - t_ - b_); }

  void line(const std::vector<std::pair<double, double>>& pts, const std::string& color, const std::string& dash,
            double width = 1.8, bool right = false, bool markers = true, const std::string& cls = "series") {
    if (pts.empty()) return;
    std::string d;
    for (const auto& [x, y] : pts) d += (d.empty() ? "" : " ") + px(X(x)) + "," + px(right ? Y2(y) : Y(y));
    body_ << "<polyline class=\"" << cls << "\" fill=\"none\" stroke=\"" << color << "\" stroke-width=\"" << width
          << "\"" << (dash.empty() ? "" : " stroke-dasharray=\"" + dash + "\"") << " points=\"" << d << "\"/>\n";
    if (markers)
      for (const auto& [x, y] : pts)
        body_ << "<circle cx=\"" << px(X(x)) << "\" cy=\"" << px(right ? Y2(y) : Y(y)) << "\" r=\"2.6\" fill=\""
              << color << "\"/>\n";
  }
  void point(double x, double y, const std::string& color, double r, const std::string& title,
             const std::string& shape = "circle") {
    if (shape == "square")
      body_ << "<rect x=\"" << px(X(x) - r) << "\" y=\"" << px(Y(y) - r) << "\" width=\"" << px(2 * r) << "\" height=\""
            << px(2 * r) << "\" fill=\"" << color << "\" stroke=\"#000\" stroke-width=\"0.8\"><title>" << esc(title)
            << "</title></rect>\n";
    else
      body_ << "<circle class=\"pt\" cx=\"" << px(X(x)) << "\" cy=\"" << px(Y(y)) << "\" r=\"" << r << "\" fill=\""
            << color << "\" fill-opacity=\"0.75\"><title>" << esc(title) << "</title></circle>\n";
  }
  void legend(const std::string& text, const std::string& color, const std::string& dash) {
    legend_.push_back({text, color, dash});
  }
  void raw(const std::string& s) { body_ << s; }

  std::string svg() const {
    const int lw = legend_.empty() ? 0 : 150;
    std::ostringstream s;
    s << "<svg class=\"plot\" id=\"" << id_ << "\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w_ + lw
      << "\" height=\"" << h_ << "\" viewBox=\"0 0 " << w_ + lw << " " << h_
      << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
    s << "<rect x=\"0\" y=\"0\" width=\"" << w_ + lw << "\" height=\"" << h_ << "\" fill=\"#fff\"/>\n";
    s << "<text x=\"" << w_ / 2 << "\" y=\"16\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\">"
      << esc(title_) << "</text>\n";
    // grid and ticks
    for (double v : ticks(x_.lo, x_.hi)) {
      s << "<line x1=\"" << px(X(v)) << "\" y1=\"" << t_ << "\" x2=\"" << px(X(v)) << "\" y2=\"" << h_ - b_
        << "\" stroke=\"#eee\"/>\n";
      s << "<text x=\"" << px(X(v)) << "\" y=\"" << h_ - b_ + 14 << "\" text-anchor=\"middle\">" << num(v)
        << "</text>\n";
    }
    for (double v : ticks(y_.lo, y_.hi)) {
      s << "<line x1=\"" << l_ << "\" y1=\"" << px(Y(v)) << "\" x2=\"" << w_ - r_ << "\" y2=\"" << px(Y(v))
        << "\" stroke=\"#eee\"/>\n";
      s << "<text x=\"" << l_ - 4 << "\" y=\"" << px(Y(v) + 4) << "\" text-anchor=\"end\">" << num(v) << "</text>\n";
    }
    if (hasY2_)
      for (double v : ticks(y2_.lo, y2_.hi))
        s << "<text x=\"" << w_ - r_ + 4 << "\" y=\"" << px(Y2(v) + 4) << "\" fill=\"" << y2c_ << "\">" << num(v)
          << "</text>\n";
    s << "<rect x=\"" << l_ << "\" y=\"" << t_ << "\" width=\"" << w_ - l_ - r_ << "\" height=\"" << h_ - t_ - b_
      << "\" fill=\"none\" stroke=\"#444\"/>\n";
    s << "<text x=\"" << (l_ + w_ - r_) / 2 << "\" y=\"" << h_ - 6 << "\" text-anchor=\"middle\">" << esc(xl_)
      << "</text>\n";
    s << "<text transform=\"translate(14," << (t_ + h_ - b_) / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
      << esc(yl_) << "</text>\n";
    if (hasY2_)
      s << "<text transform=\"translate(" << w_ - 10 << "," << (t_ + h_ - b_) / 2
        << ") rotate(90)\" text-anchor=\"middle\" fill=\"" << y2c_ << "\">" << esc(y2l_) << "</text>\n";
    s << body_.str();
    int ly = t_ + 4;
    for (const auto& e : legend_) {
      s << "<line x1=\"" << w_ + 4 << "\" y1=\"" << ly + 4 << "\" x2=\"" << w_ + 28 << "\" y2=\"" << ly + 4
        << "\" stroke=\"" << e.color << "\" stroke-width=\"2\""
        << (e.dash.empty() ? "" : " stroke-dasharray=\"" + e.dash + "\"") << "/>\n<text x=\"" << w_ + 32 << "\" y=\""
        << ly + 8 << "\">" << esc(e.text) << "</text>\n";
      ly += 15;
      if (ly > h_ - 10) break;
    }
    s << "</svg>\n";
    return s.str();
  }

 private:
  struct Entry {
    std::string text, color, dash;
  };
  std::string id_, title_, xl_, yl_, y2l_, y2c_;
  Range x_, y_, y2_;
  bool hasY2_ = false;
  int w_, h_, l_ = 62, r_ = 58, t_ = 26, b_ = 36;
  std::ostringstream body_;
  std::vector<Entry> legend_;
};

}  // namespace lm::svg
