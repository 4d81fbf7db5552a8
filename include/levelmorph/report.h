// Reports of a design run: RUN/report.html, one self-contained page with SVG plots written here (no
// JavaScript libraries): the objective along each morph path (the seed's figures 11, 13), mean and
// variance per generation (figure 14), the Pareto front for two objectives (figure 18), the lineage of
// the best shape, and pictures of the best shapes (orthographic, shaded triangles sorted by depth).
#pragma once
#include <string>

#include "levelmorph/trimesh.h"
#include "levelmorph/vec.h"

namespace lm {

/// @brief Settings of writeReport().
struct ReportOptions {
  std::string output;  // default RUN/report.html
  int pictures = 6;    // best shapes pictured
  int pictureSize = 260;
};

/// @brief What writeReport() wrote.
struct ReportSummary {
  std::string path;  // the page written
  int plots = 0;     // <svg class="plot"> elements on the page
  int shapes = 0, generations = 0;
};

/// @brief Reads RUN/store.sqlite and writes the page.
/// @param runDir  the run folder (RUN)
/// @param opt     where to write and how many pictures
/// @return the page's path and what it holds
/// @throw lm::Error when RUN holds no run (no store.sqlite), the store has no configuration or no
/// objectives, or the store cannot be read or the page written
ReportSummary writeReport(const std::string& runDir, const ReportOptions& opt = {});

/// @brief An SVG picture of a mesh: orthographic view along `view` (towards the shape), back faces
/// culled, triangles painted far to near with Lambert shading. Meshes over maxTriangles are coarsened
/// first (re-rasterised and re-extracted).
/// @param mesh          the shape
/// @param size          the picture's width and height, in pixels
/// @param view          the viewing direction
/// @param maxTriangles  the most triangles drawn as given
/// @return the <svg> element's text
std::string renderMeshSvg(const TriMesh& mesh, int size, const Vec3& view = {-1, -0.8, -0.6},
                          size_t maxTriangles = 12000);

}  // namespace lm
