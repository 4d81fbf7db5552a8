// The digital geometry kernel subcommands: voxelize, extract, info.
#include <chrono>
#include <cstdio>

#include "cli_common.h"
#include "levelmorph/error.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/vdb_io.h"

namespace lm::cli {

namespace {

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void printGrid(const SdfGrid& g) {
  const Coord d = g.voxelDims();
  const BBox b = g.worldBounds();
  std::printf("grid: %d x %d x %d voxels, voxel size %.6g, band %.3g voxels\n", d.i, d.j, d.k, g.voxelSize(),
              double(g.bandwidth()));
  std::printf("domain: [%.6g, %.6g, %.6g] - [%.6g, %.6g, %.6g]\n", b.lo.x, b.lo.y, b.lo.z, b.hi.x, b.hi.y, b.hi.z);
  std::printf("blocks: %zu leaves, %zu inside tiles, %zu total; memory %.1f MiB\n", g.leafCount(), g.insideTileCount(),
              g.blockCount(), double(g.memoryBytes()) / (1 << 20));
}

void printMesh(const MeshStats& s) {
  std::printf("triangles: %zu\nvertices: %zu\n", s.triangles, s.vertices);
  std::printf("volume: %.9g\narea: %.9g\n", s.volume, s.area);
  std::printf("bounds: [%.6g, %.6g, %.6g] - [%.6g, %.6g, %.6g]\n", s.bounds.lo.x, s.bounds.lo.y, s.bounds.lo.z,
              s.bounds.hi.x, s.bounds.hi.y, s.bounds.hi.z);
  std::printf("watertight: %s (boundary edges %zu, non-manifold edges %zu)\n", s.watertight() ? "yes" : "no",
              s.boundaryEdges, s.nonManifoldEdges);
  std::printf("oriented: %s\nshells: %zu\neuler characteristic: %lld\n", s.oriented() ? "yes" : "no", s.shells,
              (long long)s.eulerCharacteristic);
  if (s.watertight())
    std::printf("genus: %lld\n", (long long)s.genus);
  else
    std::printf("genus: undefined (surface is not closed)\n");
}

}  // namespace

void addVoxelize(CLI::App& app) {
  auto* cmd = app.add_subcommand("voxelize", "rasterise a mesh or primitive into a narrow-band SDF grid");
  struct Args {
    std::string input, output;
    LatticeOptions lattice;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("INPUT", a->input, "mesh file (.stl, .obj) or primitive spec, e.g. sphere:r=0.5")->required();
  cmd->add_option("-o,--output", a->output, "output grid (.vdb for OpenVDB, .vti for ParaView)")->required();
  addLatticeOptions(*cmd, a->lattice);
  addLatticeAnchor(*cmd, a->lattice);
  cmd->add_flag("-q,--quiet", a->quiet, "no progress line");
  cmd->callback([a] {
    checkOutput(a->output, {".vdb", ".vti"});
    const auto t0 = std::chrono::steady_clock::now();
    SdfGrid g =
        withFlagNames(latticeFlags(), [&] { return loadGrid(a->input, a->lattice, progressPrinter(a->quiet)); });
    const double tr = seconds(t0);
    writeGrid(a->output, g);
    printGrid(g);
    std::printf("rasterised in %.3f s; wrote %s\n", tr, a->output.c_str());
  });
}

void addExtract(CLI::App& app) {
  auto* cmd = app.add_subcommand("extract", "extract the zero iso-surface of a grid (marching cubes)");
  struct Args {
    std::string input, output;
    LatticeOptions lattice;
    float iso = 0;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("INPUT", a->input, "grid (.vdb, .vti), or a mesh file / primitive spec to voxelize first")
      ->required();
  cmd->add_option("-o,--output", a->output, "output surface (.stl binary, .obj or .vtp)")->required();
  cmd->add_option("--iso", a->iso, "iso-value in world units (default 0)");
  addLatticeOptions(*cmd, a->lattice);
  addLatticeAnchor(*cmd, a->lattice);
  cmd->add_flag("-q,--quiet", a->quiet, "no progress line");
  cmd->callback([a] {
    checkOutput(a->output, {".stl", ".obj", ".vtp"});
    SdfGrid g =
        withFlagNames(latticeFlags(), [&] { return loadGrid(a->input, a->lattice, progressPrinter(a->quiet)); });
    if (!(std::fabs(a->iso) < g.background())) throw Error("--iso", "must lie inside the narrow band (|iso| < band)");
    const auto t0 = std::chrono::steady_clock::now();
    TriMesh m = extractSurface(g, a->iso);
    const double te = seconds(t0);
    writeSurface(a->output, m);
    const MeshStats s = analyse(m);
    std::printf("extracted %zu triangles in %.3f s; volume %.9g, area %.9g, watertight %s; wrote %s\n", s.triangles, te,
                s.volume, s.area, s.watertight() ? "yes" : "no", a->output.c_str());
  });
}

void addInfo(CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "print mesh checks (volume, area, watertight, shells, genus) or grid facts");
  auto input = std::make_shared<std::string>();
  cmd->add_option("FILE", *input, "mesh (.stl, .obj) or grid (.vdb, .vti)")->required();
  cmd->callback([input] {
    if (isGridFile(*input)) {
      printGrid(loadGrid(*input, {}, {}));
      return;
    }
    printMesh(analyse(readMesh(*input)));
  });
}

}  // namespace lm::cli
