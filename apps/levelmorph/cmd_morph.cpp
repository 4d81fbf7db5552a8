// levelmorph morph A B ...: Breen-Whitaker morphing with frames written to a folder.
#include <algorithm>
#include <cstdio>
#include <sstream>

#include "cli_common.h"
#include "levelmorph/error.h"
#include "levelmorph/morph_run.h"

namespace lm::cli {

namespace {

// --formats: a comma list of stl, vtp, vdb. Checked before any work, so a typo costs nothing.
void parseFormats(const std::string& list, MorphOutput& out) {
  out.stl = out.vtp = out.vdb = false;
  size_t begin = 0;
  do {
    const size_t end = std::min(list.find(',', begin), list.size());
    const std::string word = list.substr(begin, end - begin);
    if (word == "stl") {
      out.stl = true;
    } else if (word == "vtp") {
      out.vtp = true;
    } else if (word == "vdb") {
      out.vdb = true;
    } else if (word.empty()) {
      throw Error("--formats", "empty entry in '" + list + "'; expected a comma list of stl, vtp, vdb");
    } else {
      throw Error("--formats",
                  "unknown format '" + word + "' in '" + list + "'; expected a comma list of stl, vtp, vdb");
    }
    begin = end + 1;
  } while (begin <= list.size());
}

}  // namespace

void addMorph(CLI::App& app) {
  auto* cmd = app.add_subcommand("morph", "morph solid A into solid B (Breen-Whitaker level-set morphing)");
  struct Args {
    std::string a, b, output, placeSource, placeTarget, region, engine = "arrival", spacing = "time", scheme = "weno5",
                                                                formats = "stl,vtp";
    int rk = 3;
    MorphOptions opt;
    bool vdb = false, quiet = false;
  };
  auto x = std::make_shared<Args>();
  cmd->add_option("A", x->a, "source: mesh file or primitive spec")->required();
  cmd->add_option("B", x->b, "target: mesh file or primitive spec")->required();
  cmd->add_option("-o,--output", x->output, "output folder (frames/, morph.pvd, summary.json, summary.csv)")
      ->required();
  addLatticeOptions(*cmd, x->opt.lattice);
  cmd->add_option("--frames", x->opt.frames, "number of saved shapes K, including A and the final B (default 25)")
      ->check(CLI::Range(2, 100000));
  cmd->add_option("--engine", x->engine, "arrival (fast marching, default) or pde (WENO5 + TVD-RK time stepping)")
      ->check(CLI::IsMember({"arrival", "pde"}));
  cmd->add_option("--spacing", x->spacing, "frame spacing: time (equal pseudo-time) or volume (equal |T xor B| steps)")
      ->check(CLI::IsMember({"time", "volume"}));
  cmd->add_option("--tolerance", x->opt.tolerance, "converged when the front is this many voxels from B (0.5)")
      ->check(positiveNumber());
  cmd->add_option("--max-time", x->opt.maxTime, "pseudo-time limit")->check(positiveNumber());
  cmd->add_option("--max-steps", x->opt.maxSteps, "PDE step limit")->check(CLI::Range(1, 1 << 30));
  cmd->add_option("--scheme", x->scheme, "PDE space scheme: weno5 (default) or first")
      ->check(CLI::IsMember({"weno5", "first"}));
  cmd->add_option("--rk", x->rk, "PDE time scheme: 3 (TVD-RK3, default), 2 or 1 (Euler)")->check(CLI::Range(1, 3));
  cmd->add_option("--cfl", x->opt.pde.cfl, "PDE CFL number (0.5)")->check(numberIn(1e-3, 1.0));
  cmd->add_option("--reinit-every", x->opt.pde.reinitEvery, "PDE steps between re-initialisations (4)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--place-source", x->placeSource, "move A first: tx,ty,tz[,rx,ry,rz[,scale]] (degrees)");
  cmd->add_option("--place-target", x->placeTarget, "move B first: tx,ty,tz[,rx,ry,rz[,scale]] (degrees)");
  cmd->add_option("--region", x->region, "morph only inside this solid (spec or mesh); the rest of A is kept");
  cmd->add_option("--formats", x->formats,
                  "frame files to write, a comma list of stl, vtp, vdb (default stl,vtp); morph.pvd (the ParaView "
                  "animation) needs vtp and is not written without it")
      ->type_name("LIST");
  cmd->add_flag("--vdb", x->vdb, "also write each frame as an OpenVDB level set (adds vdb to --formats)");
  cmd->add_flag("-q,--quiet", x->quiet, "no progress line");
  cmd->callback([x] {
    MorphOutput out;
    parseFormats(x->formats, out);
    out.vdb = out.vdb || x->vdb;
    Solid a = loadSolid(x->a), b = loadSolid(x->b);
    if (!x->placeSource.empty()) a = a.transformed(parsePlacement(x->placeSource, "--place-source"));
    if (!x->placeTarget.empty()) b = b.transformed(parsePlacement(x->placeTarget, "--place-target"));
    MorphOptions opt = x->opt;
    opt.engine = x->engine == "pde" ? MorphEngine::Pde : MorphEngine::Arrival;
    opt.spacing = x->spacing == "volume" ? FrameSpacing::Volume : FrameSpacing::Time;
    opt.pde.space = x->scheme == "first" ? SpatialScheme::FirstOrder : SpatialScheme::Weno5;
    opt.pde.time = x->rk == 3 ? TimeScheme::Rk3 : (x->rk == 2 ? TimeScheme::Rk2 : TimeScheme::Euler);
    if (!x->region.empty()) opt.region = loadSolid(x->region);
    out.dir = x->output;
    out.sourceName = x->a;
    out.targetName = x->b;
    const MorphResult r =
        withFlagNames(morphFlags(), [&] { return morphToFolder(a, b, opt, out, progressPrinter(x->quiet)); });
    const FrameRecord& last = r.frames.back();
    std::printf("morph %s -> %s: %zu frames, voxel %.6g, engine %s, final time %.4g%s\n", x->a.c_str(), x->b.c_str(),
                r.frames.size(), r.voxelSize, x->engine.c_str(), r.finalTime,
                r.steps > 0 ? (", " + std::to_string(r.steps) + " steps").c_str() : "");
    std::printf("final frame: volume %.6g, distance to target %.3f voxels, |T xor B| %.4g; %s\n", last.volume,
                last.maxDistanceVoxels, last.symmetricDifference, r.converged ? "converged" : "NOT converged");
    if (!r.note.empty()) std::printf("note: %s\n", r.note.c_str());
    std::printf("wrote %s%s\n", x->output.c_str(), out.vtp ? " (open morph.pvd in ParaView)" : "");
  });
}

}  // namespace lm::cli
