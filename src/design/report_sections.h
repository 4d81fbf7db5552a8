// Internal to the design layer: sections of RUN/report.html that belong to one evaluator.
#pragma once
#include <string>
#include <vector>

#include "levelmorph/store.h"

namespace lm {

struct ReportShape {
  std::string label;  // e.g. "parent A (#1)", "best eta (#31)"
  const ShapeRecord* shape = nullptr;
};

// Film cooling (figures 18-19): eta(x/D) of `curves`, eta contour pictures of `contours`, read from each
// shape's case folder. Empty when none of them has film-cooling results.
std::string filmCoolingSection(const std::vector<ReportShape>& curves, const std::vector<ReportShape>& contours);

}  // namespace lm
