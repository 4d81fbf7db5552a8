// The scripting API's OpenFOAM objectives and the film-cooling shapes (include/levelmorph/api.h): option
// tables in, the same EvaluatorSpec and factory the command line uses.
#include "levelmorph/api.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluator_spec.h"
#include "levelmorph/film_cooling.h"
#include "options.h"

namespace lm::api {

namespace {

// The geometry options the film-cooling operations share.
FilmCoolingGeometry geometryOf(const Options& opts, std::string_view op) {
  FilmCoolingGeometry g;
  g.diameter = number(opts, op, "diameter", g.diameter);
  g.inclinationDeg = number(opts, op, "inclination", g.inclinationDeg);
  g.lengthOverD = number(opts, op, "length", g.lengthOverD);
  if (find(opts, "pitch")) g.pitchOverD = number(opts, op, "pitch", g.pitchOverD);
  if (find(opts, "exit_fraction")) g.exitFraction = number(opts, op, "exit_fraction", g.exitFraction);
  return g;
}

// A library error named by its spec field becomes one of `op` naming the option.
template <class F>
auto asOption(std::string_view op, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const Error& e) {
    static const char* const fields[][2] = {{"re", "re"},
                                            {"reynolds", "re"},
                                            {"iterations", "iterations"},
                                            {"average_window", "average"},
                                            {"min_iterations", "min_iterations"},
                                            {"warm_min_iterations", "warm_min_iterations"},
                                            {"placements", "placements"},
                                            {"np", "np"},
                                            {"mesh", "mesh"},
                                            {"timeout_seconds", "timeout"},
                                            {"blowing_ratio", "blowing_ratio"},
                                            {"plenum_total_pressure", "plenum_pressure"},
                                            {"diameter", "diameter"},
                                            {"inclination", "inclination"},
                                            {"length", "length"},
                                            {"pitch", "pitch"},
                                            {"exit_fraction", "exit_fraction"},
                                            {"shape", "shape"}};
    for (const auto& [field, option] : fields)
      if (e.source() == field) throw Error(std::string(op), "option '" + std::string(option) + "': " + e.problem());
    throw;
  }
}

}  // namespace

std::shared_ptr<Evaluator> openfoamObjective(const std::string& flowCase, const Options& opts) {
  const std::string_view op = "openfoam";
  checkOptions(op, opts);
  EvaluatorSpec spec;
  spec.kind = "openfoam";
  spec.flowCase = flowCase;
  spec.timeoutSeconds = number(opts, op, "timeout", 0);
  const std::string mesh = string(opts, op, "mesh", "");
  return asOption(op, [&]() -> std::shared_ptr<Evaluator> {
    checkEvaluatorKind(spec);
    if (flowCase == "film-cooling") {
      FilmCoolingOptions& fc = spec.filmCooling;
      fc.geometry = geometryOf(opts, op);
      if (!mesh.empty()) applyFilmCoolingPreset(fc.mesh, mesh);
      fc.conditions.reynolds = number(opts, op, "re", fc.conditions.reynolds);
      fc.iterations = int(integer(opts, op, "iterations", fc.iterations, 1, 1000000));
      fc.averageWindow = int(integer(opts, op, "average", fc.averageWindow, 1, 1000000));
      fc.minIterations = int(integer(opts, op, "min_iterations", fc.minIterations, 0, 1000000));
      fc.warmMinIterations = int(integer(opts, op, "warm_min_iterations", fc.warmMinIterations, 0, 1000000));
      fc.warmStart = boolean(opts, op, "warm_start", fc.warmStart);
      fc.simplec = boolean(opts, op, "simplec", fc.simplec);
      for (const char* drag : {"stop_when_converged", "placements"})
        if (find(opts, drag)) throw Error("openfoam", std::string("option '") + drag + "' belongs to the drag case");
      fc.np = int(integer(opts, op, "np", fc.np, 1, 4096));
      fc.conditions.plenumTotalPressure = number(opts, op, "plenum_pressure", fc.conditions.plenumTotalPressure);
      if (find(opts, "blowing_ratio")) {
        if (find(opts, "plenum_pressure"))
          throw Error("openfoam", "give 'blowing_ratio' or 'plenum_pressure', not both");
        fc.conditions.blowingRatio = number(opts, op, "blowing_ratio", 0);
      }
    } else {
      for (const char* film : {"blowing_ratio", "plenum_pressure", "diameter", "inclination", "length", "pitch"})
        if (find(opts, film))
          throw Error("openfoam", std::string("option '") + film + "' belongs to the film-cooling case");
      OpenFoamOptions& of = spec.openfoam;
      if (!mesh.empty()) applyMeshPreset(of, mesh);
      of.re = number(opts, op, "re", of.re);
      of.iterations = int(integer(opts, op, "iterations", of.iterations, 1, 1000000));
      of.averageWindow = int(integer(opts, op, "average", of.averageWindow, 1, 1000000));
      of.stopWhenConverged = boolean(opts, op, "stop_when_converged", of.stopWhenConverged);
      of.minIterations = int(integer(opts, op, "min_iterations", of.minIterations, 0, 1000000));
      of.warmMinIterations = int(integer(opts, op, "warm_min_iterations", of.warmMinIterations, 0, 1000000));
      of.warmStart = boolean(opts, op, "warm_start", of.warmStart);
      of.simplec = boolean(opts, op, "simplec", of.simplec);
      of.placements = int(integer(opts, op, "placements", of.placements, 1, 64));
      of.np = int(integer(opts, op, "np", of.np, 1, 4096));
    }
    return makeEvaluator(spec);
  });
}

Solid filmCoolingHoleSolid(const std::string& shape, const Options& opts) {
  const std::string_view op = "film_cooling_hole";
  checkOptions(op, opts);
  return asOption(op, [&] {
    const FilmCoolingGeometry g = geometryOf(opts, op);
    FilmCoolingOptions o;
    o.geometry = g;
    (void)planFilmCooling(o);  // the geometry's checks, by field
    return filmCoolingHole(g, shape, boolean(opts, op, "exit_only", true));
  });
}

Solid filmCoolingRegionSolid(const Options& opts) {
  const std::string_view op = "film_cooling_region";
  checkOptions(op, opts);
  return asOption(op, [&] {
    FilmCoolingOptions o;
    o.geometry = geometryOf(opts, op);
    (void)planFilmCooling(o);
    return filmCoolingRegion(o.geometry);
  });
}

}  // namespace lm::api
