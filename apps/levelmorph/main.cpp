// levelmorph: design shapes by morphing them. The command line is a thin layer over the library.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli_common.h"
#include "levelmorph/error.h"

int main(int argc, char** argv) {
  CLI::App app{
      "levelmorph: digital geometry and level-set morphing (GT2018-76862)\n"
      "INPUT may be a mesh file (.stl, .obj) or a primitive spec such as sphere:r=0.5,\n"
      "box:size=0.8, cylinder:r=0.3,h=1, cone:r=0.5,h=1, torus:R=0.4,r=0.1, prism:side=0.5,h=1,\n"
      "capsule:r=0.2,h=0.6, with optional at=x,y,z rot=rx,ry,rz (degrees) scale=s.",
      "levelmorph"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "levelmorph 0.1.0");
  lm::cli::addVoxelize(app);
  lm::cli::addExtract(app);
  lm::cli::addInfo(app);
  lm::cli::addMorph(app);
  lm::cli::addEvaluate(app);
  lm::cli::addRun(app);
  lm::cli::addOptimize(app);
  lm::cli::addReport(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "levelmorph: %s\n", e.what());
    return 2;
  } catch (const lm::Error& e) {
    std::fprintf(stderr, "levelmorph: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "levelmorph: out of memory; use a coarser --res or --voxel\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "levelmorph: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
