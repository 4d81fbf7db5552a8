#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "design_support.h"
#include "levelmorph/report.h"
#include "report_support.h"
#include "test_support.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

TEST(Report, RenderMeshSvgPaintsVisibleFaces) {
  const TriMesh box = test::boxMesh({0, 0, 0}, {1, 1, 1});
  const std::string svg = renderMeshSvg(box, 200);
  size_t polys = 0;
  for (size_t p = svg.find("<polygon"); p != std::string::npos; p = svg.find("<polygon", p + 1)) ++polys;
  EXPECT_EQ(polys, 6u);  // three faces seen from a corner, two triangles each
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  // Large meshes are coarsened before painting.
  const TriMesh sphere = test::uvSphere(1, {0, 0, 0}, 60000);
  const std::string s2 = renderMeshSvg(sphere, 200, {-1, -0.8, -0.6}, 4000);
  size_t p2 = 0;
  for (size_t p = s2.find("<polygon"); p != std::string::npos; p = s2.find("<polygon", p + 1)) ++p2;
  EXPECT_GT(p2, 100u);
  EXPECT_LT(p2, 6000u);
}

TEST(Report, EveryPlotIsWritten) {
  const std::string dir = test::reportRun("report_fast");
  const ReportSummary s = writeReport(dir);
  EXPECT_EQ(s.path, (fs::path(dir) / "report.html").string());
  std::ifstream in(s.path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string html = ss.str();
  for (const char* id : {"id=\"path-ga-symdiff\"", "id=\"path-ga-volume\"", "id=\"path-explore-1-symdiff\"",
                         "id=\"generations\"", "id=\"pareto\"", "id=\"lineage\""})
    EXPECT_NE(html.find(id), std::string::npos) << id;
  EXPECT_EQ(s.plots, 7);  // path plots for 2 objectives x 2 phases, generations, Pareto front, lineage
  EXPECT_NE(html.find("<svg class=\"shape\""), std::string::npos);
  EXPECT_NE(html.find("Best shape: #"), std::string::npos);
  EXPECT_THROW(writeReport(test::tempDir("report_empty")), Error);
}

}  // namespace
}  // namespace lm
