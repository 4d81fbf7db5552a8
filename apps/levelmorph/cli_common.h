// Pieces shared by the levelmorph subcommands: reading inputs, lattice options, progress, output.
#pragma once
#include <CLI/CLI.hpp>
#include <map>
#include <string>
#include <vector>

#include "levelmorph/error.h"
#include "levelmorph/evaluator_spec.h"
#include "levelmorph/file_io.h"
#include "levelmorph/film_cooling.h"
#include "levelmorph/openfoam.h"
#include "levelmorph/progress.h"
#include "levelmorph/rasterise.h"
#include "levelmorph/sdf_grid.h"
#include "levelmorph/solid.h"

namespace lm::cli {

// Inputs and outputs by extension are the io layer's (levelmorph/file_io.h: loadSolid, readGrid, writeGrid,
// writeSurface), the same the scripting layers call.
// A grid from a .vdb or .vti file, or rasterised from a mesh file / primitive spec with `lattice`.
SdfGrid loadGrid(const std::string& input, const LatticeOptions& lattice, const ProgressFn& progress);

// Checks for numeric options. CLI11's PositiveNumber and Range let NaN through (every comparison with it is
// false) and print their limits with std::to_string (--voxel 0 named a 310-digit bound); these refuse
// NaN and infinities and say what is wanted in a few words. numberIn is [lo, hi], or (lo, hi] when aboveLo.
CLI::Validator numberIn(double lo, double hi, bool aboveLo = false);
CLI::Validator positiveNumber();
CLI::Validator nonNegativeNumber();

// --res / --voxel / --band on a subcommand.
void addLatticeOptions(CLI::App& cmd, LatticeOptions& opt);
// --anchor X,Y,Z (voxelize, extract): LatticeOptions::anchor.
void addLatticeAnchor(CLI::App& cmd, LatticeOptions& opt);

// Progress on stderr: a rewritten line on a terminal, a few plain lines otherwise.
ProgressFn progressPrinter(bool quiet);

// Fails early, before any work, when `path` has none of `extensions` or its folder does not exist.
void checkOutput(const std::string& path, const std::vector<std::string>& extensions);

// A placement "tx,ty,tz[,rx,ry,rz[,scale]]": scale, then rotation (degrees about x, y, z), then translation.
// `option` names the flag in errors.
Similarity parsePlacement(const std::string& text, const std::string& option);

// OpenFOAM mesh and domain options on a subcommand: --mesh PRESET (default, coarse), --background-cells,
// --surface-level, --wake-level, --layers, --upstream, --downstream, --lateral; and when a solve stops:
// --min-iterations, --warm-min-iterations, --fixed-iterations.
void addFlowMeshOptions(CLI::App& cmd, OpenFoamOptions& of, std::string& preset);
// After parsing: the preset, then the mesh options given on the command line over it.
void applyFlowMeshOptions(const CLI::App& cmd, OpenFoamOptions& of, const std::string& preset);

// Film-cooling options on a subcommand (OpenFOAM case film-cooling): --blowing-ratio, --plenum-pressure,
// --diameter, --inclination, --hole-length, --pitch. The shared flow flags (--re, --iterations, --average,
// --np, --mesh tiny|coarse|fine) are read from the drag's options by filmCoolingFromFlags.
struct FilmCoolingArgs {
  FilmCoolingOptions fc;
  double blowingRatio = 0;  // > 0: the target blowing ratio (FilmCoolingConditions::blowingRatio)
};
void addFilmCoolingOptions(CLI::App& cmd, FilmCoolingArgs& a);
// After parsing: the film-cooling options with the shared flow flags that were given on the command line.
FilmCoolingOptions filmCoolingFromFlags(const CLI::App& cmd, const FilmCoolingArgs& a, const OpenFoamOptions& of,
                                        const std::string& preset);

// The library names evaluator settings by their spec field ("iterations", "objectives"); a subcommand maps
// them to its own flags ("--iterations", "--objective") when it reports an error.
using FlagNames = std::map<std::string, std::string>;
// The evaluator flags `evaluate` and `optimize` share, with `resolutionFlag` for the geometric lattice
// (--res in evaluate, --eval-res in optimize).
FlagNames evaluatorFlags(const std::string& resolutionFlag);

// The lattice's fields (LatticeOptions) as voxelize, extract and morph spell them: --res, --voxel, --band.
FlagNames latticeFlags();
// The morph's fields (MorphOptions, MorphOutput) as `morph` spells them, the lattice's among them.
FlagNames morphFlags();
// The optimiser's fields (OptimizeOptions) as `optimize` spells them, with its evaluator's
// (evaluatorFlags("--eval-res")). The morph lattice's errors do not reach it: a path that cannot be
// morphed is recorded with its reason.
FlagNames optimizeFlags();

// Runs `f`; an lm::Error whose source is a field in `flags` is thrown again naming the flag instead.
template <class F>
auto withFlagNames(const FlagNames& flags, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const Error& e) {
    const auto it = flags.find(e.source());
    if (it == flags.end()) throw;
    throw Error(it->second, e.problem());
  }
}

void addVoxelize(CLI::App& app);
void addExtract(CLI::App& app);
void addInfo(CLI::App& app);
void addMorph(CLI::App& app);
void addEvaluate(CLI::App& app);
void addRun(CLI::App& app);
void addOptimize(CLI::App& app);
void addReport(CLI::App& app);

}  // namespace lm::cli
