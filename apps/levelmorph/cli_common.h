// Pieces shared by the levelmorph subcommands: reading inputs, lattice options, progress, output.
#pragma once
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "levelmorph/progress.h"
#include "levelmorph/rasterise.h"
#include "levelmorph/sdf_grid.h"
#include "levelmorph/solid.h"

namespace lm::cli {

// A mesh file (.stl, .obj) or a primitive spec ("sphere:r=0.5").
Solid loadSolid(const std::string& input);
// A grid from a .vdb file, or rasterised from a mesh file / primitive spec with `lattice`.
SdfGrid loadGrid(const std::string& input, const LatticeOptions& lattice, const ProgressFn& progress);

// --res / --voxel / --band on a subcommand.
void addLatticeOptions(CLI::App& cmd, LatticeOptions& opt);

// Progress on stderr: a rewritten line on a terminal, a few plain lines otherwise.
ProgressFn progressPrinter(bool quiet);

// Fails early, before any work, when `path` has none of `extensions` or its folder does not exist.
void checkOutput(const std::string& path, const std::vector<std::string>& extensions);
// Writes a grid by extension: .vdb or .vti.
void writeGrid(const std::string& path, const SdfGrid& grid);
// Writes a surface by extension: .stl, .obj or .vtp.
void writeSurface(const std::string& path, const TriMesh& mesh);

std::string lowerExtension(const std::string& path);

void addVoxelize(CLI::App& app);
void addExtract(CLI::App& app);
void addInfo(CLI::App& app);
void addMorph(CLI::App& app);
void addEvaluate(CLI::App& app);
void addRun(CLI::App& app);
void addOptimize(CLI::App& app);
void addReport(CLI::App& app);

}  // namespace lm::cli
