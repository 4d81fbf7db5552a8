#include "levelmorph/report.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "design_support.h"
#include "levelmorph/grid_study.h"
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

// Issue 15: a grid study (RUN/gci.json, written by `levelmorph report RUN --gci`) becomes a section with each
// shape's values, cells and GCI, and the verdict on the best shape's advantage; the shape table says where
// each evaluation started from. The study here is written by hand (the real one runs OpenFOAM), with
// Celik et al.'s table-1 order and GCI (p 1.53, 2.2 %) for the best shape.
TEST(Report, GridStudySectionAndStartedFrom) {
  const std::string dir = test::reportRun("report_gci");
  const GridConvergence pg = gridConvergence(1.05, 1.1, 1.2, 1.5, 1.4);
  ASSERT_TRUE(pg.ok);
  // Through the JSON the study function writes: the fields read back.
  {
    std::ofstream o((fs::path(dir) / "gci.json").string());
    o << R"({"objective":"cd","levels":["coarse","default","fine"],"shapes":[)"
      << R"({"label":"parent A","shape_id":1,"values":[1.2,1.1,1.05],"cells":[7000,20000,70000],"r21":1.5,"r32":1.4,)"
      << R"("gci":{"ok":true,"p":)" << pg.p << R"(,"extrapolated":)" << pg.extrapolated << R"(,"gci_fine":)"
      << pg.gciFine << R"(,"note":""}},)"
      << R"({"label":"best","shape_id":2,"values":[0.5,0.49,0.485],"cells":[7000,20000,70000],"r21":1.5,"r32":1.4,)"
      << R"("gci":{"ok":true,"p":1.53,"extrapolated":0.48,"gci_fine":0.022,"note":""}}]})";
  }
  const auto back = readGridStudy(dir);
  ASSERT_TRUE(back);
  ASSERT_EQ(back->shapes.size(), 2u);
  EXPECT_EQ(back->shapes[1].values[2], 0.485);
  EXPECT_EQ(back->shapes[1].gci.gciFine, 0.022);
  writeReport(dir);
  std::ifstream in((fs::path(dir) / "report.html").string());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string html = ss.str();
  EXPECT_NE(html.find("<h2>Discretisation uncertainty</h2>"), std::string::npos);
  EXPECT_NE(html.find("2.2 %"), std::string::npos);  // GCI_fine of the best shape
  // 0.485 against 1.05: an advantage of 0.565, larger than the bands (0.022 * 0.485 + the parent's).
  EXPECT_NE(html.find("the advantage is larger than the mesh error"), std::string::npos);
  EXPECT_NE(html.find("<th>started from</th>"), std::string::npos);
  EXPECT_NE(html.find("<td class=l>cold</td>"), std::string::npos);  // the test objective takes no hints
}

// runGridStudy end to end, on an objective with a known discretisation error: phi(h) = 1 + 0.5 h^2, h = 1/N
// for N = the level's geometric.resolution, and N^3 cells. The study must pick the run's three parents and
// its best shape, recover the order 2 and the extrapolated 1 (Richardson is exact for a pure power law; the
// ratios differ, 20/15 and 15/10, so p comes from Celik's fixed-point iteration: 1e-6), write gci.json, and
// reuse every finished level when called again.
TEST(GridStudy, RecoversAKnownOrderAndReusesFinishedLevels) {
  const std::string dir = test::reportRun("grid_study");
  struct PowerLaw : Evaluator {
    int n;
    int* calls;
    PowerLaw(int n, int* calls) : n(n), calls(calls) {}
    std::string name() const override { return "powerlaw:n=" + std::to_string(n); }
    std::vector<std::string> objectiveNames() const override { return {"symdiff"}; }
    Evaluation evaluate(const std::string&, const std::string&, uint64_t) override {
      ++*calls;
      Evaluation e;
      e.status = Evaluation::Status::Done;
      e.objectives["symdiff"] = 1 + 0.5 / (double(n) * n);
      e.diagnostics["cells"] = double(n) * n * n;
      return e;
    }
  };
  int calls = 0;
  const EvaluatorFactory make = [&](const EvaluatorSpec& s) -> std::unique_ptr<Evaluator> {
    return std::make_unique<PowerLaw>(s.geometric.resolution, &calls);
  };
  std::vector<GridStudyLevel> levels;
  for (int n : {10, 15, 20}) {
    GridStudyLevel l{"n" + std::to_string(n), {}};
    l.spec.geometric.resolution = n;
    levels.push_back(l);
  }
  const GridStudy g = runGridStudy(dir, levels, {}, make);
  EXPECT_EQ(g.objective, "symdiff");
  ASSERT_GE(g.shapes.size(), 3u);  // the three parents, and the best shape unless it is one of them
  EXPECT_EQ(calls, int(3 * g.shapes.size()));
  for (const auto& s : g.shapes) {
    ASSERT_TRUE(s.gci.ok) << s.label << ": " << s.gci.note;
    EXPECT_NEAR(s.r21, 20.0 / 15, 1e-12);
    EXPECT_NEAR(s.r32, 1.5, 1e-12);
    EXPECT_NEAR(s.gci.p, 2, 1e-6) << s.label;
    EXPECT_NEAR(s.gci.extrapolated, 1, 1e-6) << s.label;
    EXPECT_TRUE(fs::exists(fs::path(dir) / "gci" / std::to_string(s.shapeId) / "n20" / "result.json"));
  }
  const auto back = readGridStudy(dir);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->shapes.size(), g.shapes.size());
  runGridStudy(dir, levels, {}, make);
  EXPECT_EQ(calls, int(3 * g.shapes.size()));  // every level was reused
  // An evaluator that does not return the run's objective 1 stops the study before any evaluation.
  struct Other : PowerLaw {
    using PowerLaw::PowerLaw;
    std::vector<std::string> objectiveNames() const override { return {"cd"}; }
  };
  const EvaluatorFactory other = [&](const EvaluatorSpec&) -> std::unique_ptr<Evaluator> {
    return std::make_unique<Other>(10, &calls);
  };
  EXPECT_THROW(runGridStudy(dir, levels, {}, other), Error);
  EXPECT_EQ(calls, int(3 * g.shapes.size()));
}

// The cases' own levels: the film-cooling study takes coarse, medium, fine; the drag study coarse, default,
// fine; an evaluator without meshes, and a preset the case does not know, are errors naming the setting.
TEST(GridStudy, PresetLevelsOfEachCase) {
  EvaluatorSpec film;
  film.kind = "openfoam";
  film.flowCase = "film-cooling";
  EXPECT_EQ(defaultGridLevels(film), (std::vector<std::string>{"coarse", "medium", "fine"}));
  const auto fl = presetLevels(film, defaultGridLevels(film));
  ASSERT_EQ(fl.size(), 3u);
  EXPECT_EQ(fl[1].spec.filmCooling.mesh.cellsPerD, 6);
  EXPECT_EQ(fl[2].spec.filmCooling.mesh.cellsPerD, 8);
  EvaluatorSpec drag;
  drag.kind = "openfoam";
  EXPECT_EQ(defaultGridLevels(drag), (std::vector<std::string>{"coarse", "default", "fine"}));
  EXPECT_EQ(presetLevels(drag, defaultGridLevels(drag)).size(), 3u);
  try {
    presetLevels(film, {"coarse", "default", "fine"});
    ADD_FAILURE() << "the film-cooling case has no preset 'default'";
  } catch (const Error& e) {
    EXPECT_EQ(e.source(), "mesh");
    EXPECT_NE(e.problem().find("medium"), std::string::npos) << e.what();  // the known presets are listed
  }
  EXPECT_THROW(defaultGridLevels(EvaluatorSpec{}), Error);  // geometric
}

}  // namespace
}  // namespace lm
