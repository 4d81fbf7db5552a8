// Film-cooling domain: the parent holes, the morphed region, the flow conditions of table 2 and the
// plate piece that snappyHexMesh carves the hole's column with.
#include <algorithm>
#include <cmath>

#include "levelmorph/error.h"
#include "levelmorph/film_cooling.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/rasterise.h"

namespace lm {

namespace {

constexpr double kPi = 3.14159265358979323846;

void requirePositive(const char* field, double v) {
  if (!(v > 0) || !std::isfinite(v)) throw Error(field, "must be a positive number");
}

// Rotation that takes a primitive's z axis onto the hole's axis (cos a, sin a, 0). Its local x goes to
// (sin a, -cos a, 0), downstream and down; `flip` turns it the other way, (-sin a, cos a, 0).
// rotationDeg is extrinsic x, then y, then z: Rx(-90) takes z to +y and y to -z, Rz(a - 90) then tilts
// +y onto the axis; Rx(+90), Rz(a + 90) gives the same axis with local x reversed.
Solid alongAxis(const Solid& s, double inclinationDeg, bool flip) {
  return flip ? s.rotatedDeg({90, 0, 90 + inclinationDeg}) : s.rotatedDeg({-90, 0, inclinationDeg - 90});
}

// Sets p.pOutlet, the outlet's static pressure, and p.coolantFlowPlanned, the coolant's flow it assumes, from
// the plan's mainstream and ideal jet.
void planOutlet(FilmCoolingPlan& p, const FilmCoolingConditions& c) {
  // The coolant joins the mainstream between the inlet and the outlet, which have the same section, and the
  // plate's friction acts between them, so with the outlet at pInf the cross-flow inlet ran 7.7 % under the
  // planned flow (Re 9 225 on the coarse preset at table 2; the coolant is 7 % of it). A
  // total-enthalpy balance at the cross-flow's total pressure (no losses) took back half of that (Re 9 662).
  // So the outlet is put where the channel's x-momentum balance puts it, the inlet at (pInf, uInf):
  //   pInf A + m uInf + mc Uc cos(alpha) - F = pOut A + (m + mc) Uout,
  // the coolant's flow mc estimated as the ideal jet times kPlannedDischarge (or, for a target blowing
  // ratio, as that ratio of the mainstream's mass flux), its velocity Uc at the ideal jet's density, the
  // outlet's temperature the two total enthalpies mixed, and F the plate's friction over the channel's
  // length, a turbulent flat plate from the inlet: cf = 0.074 Re_L^-0.2 (Prandtl's 1/7-power law).
  const double R = kGasConstantAir, D = p.D;
  const double area = p.height * p.halfPitch, holeArea = 0.125 * kPi * D * D;
  const double mMain = p.rhoInf * p.uInf * area;
  p.coolantFlowPlanned =
      c.blowingRatio > 0 ? c.blowingRatio * p.rhoInf * p.uInf * holeArea : kPlannedDischarge * p.massFlowIdeal;
  const double mc = p.coolantFlowPlanned, mOut = mMain + mc;
  const double t0Out = (mMain * c.crossflowTotalTemperature + mc * c.plenumTotalTemperature) / mOut;
  const double jetMomentum = mc * mc / (p.rhoJetIdeal * holeArea) * p.cosA;
  const double lengthRe = p.rhoInf * p.uInf * (p.x1 - p.x0) / p.muInf;
  const double friction =
      0.5 * p.rhoInf * p.uInf * p.uInf * 0.074 * std::pow(lengthRe, -0.2) * (p.x1 - p.x0) * p.halfPitch;
  const double momentumIn = p.pInf * area + mMain * p.uInf + jetMomentum - friction;
  auto momentumOut = [&](double pOut) {
    // Uout from mOut = rho U A with T = t0Out - U^2 / (2 cp): a quadratic in U, its subsonic root.
    const double b = mOut * R / (pOut * area), q = b / (2 * kCpAir);
    const double u = (std::sqrt(1 + 4 * q * b * t0Out) - 1) / (2 * q);
    return pOut * area + mOut * u;
  };
  double lo = 0.5 * p.pInf, hi = p.pInf;
  if (!(momentumOut(lo) < momentumIn) || !(momentumOut(hi) > momentumIn))
    throw Error("reynolds",
                "no outlet pressure between half the mainstream's static pressure and it passes the "
                "mainstream and the coolant");
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (momentumOut(mid) < momentumIn ? lo : hi) = mid;
  }
  p.pOutlet = 0.5 * (lo + hi);
}

}  // namespace

double sutherlandViscosity(double temperature) { return 1.458e-6 * std::pow(temperature, 1.5) / (temperature + 110.4); }

std::vector<std::string> filmCoolingHoleShapes() { return {"circle", "square", "triangle"}; }

Solid filmCoolingHole(const FilmCoolingGeometry& g, const std::string& shape, bool exitOnly) {
  const double D = g.diameter, a = g.inclinationDeg * kPi / 180;
  const double L = g.lengthOverD * D, t = L * std::sin(a);
  // Long enough that both end caps lie clear of the plate for any cross-section within 0.8 D of the axis.
  const double ext = (0.8 * std::cos(a) / std::sin(a) + 0.5) * D + 0.25 * D / std::sin(a);
  const double len = L + 2 * ext;
  const Vec3 centre{-0.5 * L * std::cos(a), -0.5 * t, 0};
  const double area = 0.25 * kPi * D * D;
  auto place = [&](const Solid& s, bool flip) { return alongAxis(s, g.inclinationDeg, flip).translated(centre); };
  const Solid round = place(Solid::cylinder(0.5 * D, len), false);
  Solid shaped = round;
  if (shape == "square") {
    const double side = std::sqrt(area);
    shaped = place(Solid::box({side, side, len}), false);
  } else if (shape == "triangle") {
    shaped = place(Solid::prism(std::sqrt(4 * area / std::sqrt(3.0)), len), true);
  } else if (shape != "circle") {
    throw Error("shape", "'" + shape + "': unknown hole shape (known: circle, square, triangle)");
  }
  if (!exitOnly || shape == "circle") return shaped;
  // The exit part: everything above y = -exitFraction * t (the same bound as filmCoolingRegion).
  const double big = 4 * (L + 2 * ext);
  const Solid exitSlab = Solid::box({big, big, big}).translated({0, -g.exitFraction * t + 0.5 * big, 0});
  return (shaped & exitSlab) | (round - exitSlab);
}

Solid filmCoolingRegion(const FilmCoolingGeometry& g) {
  const double D = g.diameter, a = g.inclinationDeg * kPi / 180;
  const double t = g.lengthOverD * D * std::sin(a);
  const double big = 8 * (g.lengthOverD + 4) * D;
  return Solid::box({big, big, big}).translated({0, -g.exitFraction * t + 0.5 * big, 0});
}

std::vector<std::string> filmCoolingPresetNames() { return {"tiny", "coarse", "medium", "fine"}; }

void applyFilmCoolingPreset(FilmCoolingMesh& m, const std::string& name) {
  const FilmCoolingMesh d;
  m = d;
  if (name == "coarse") return;
  if (name == "tiny") {
    m.cellsPerD = 2;
    m.channelCellsY = 6;
    m.wallGrading = 4;
    m.surfaceLevel = 1;
    m.featureLevel = 0;  // the rim at the surface's level and no near-field box: the quick tests' cells
    m.jetLevel = 0;      // and times as measured
    m.nearLevel = 0;
    m.lateralSplits = 0;
  } else if (name == "medium" || name == "fine") {
    // The coarse preset one step finer everywhere (the grid study's family): 1.5x and 2x the cells across D,
    // so the rim (feature level 3) is D/48 and D/64 and the near-field box (level 2) D/24 and D/32. The
    // channel's background rows (before the boxes refine them) are 0.103 D at the plate and 0.83 D at the top
    // on coarse, 0.055 and 0.66 D on medium, 0.041 and 0.49 D on fine: fine's rows chosen so both shrink by
    // medium's 4/3. The exit's cells split twice across the row as on coarse (D/96 and D/128). Round hole at
    // table 2: 531,537 and 1,266,182 cells (385,425 and 925,639 without the split; docs/FLOW.md, "Two
    // splits across the row"). The fine preset is meant for Slurm + MPI; the paper's mesh had 1.2 M cells.
    const bool fine = name == "fine";
    m.cellsPerD = fine ? 8 : 6;
    m.channelCellsY = fine ? 27 : 20;
    m.wallGrading = 12;
  } else {
    std::string list;
    for (const auto& n : filmCoolingPresetNames()) list += (list.empty() ? "" : ", ") + n;
    throw Error("mesh", "'" + name + "': unknown film-cooling mesh preset (known: " + list + ")");
  }
}

FilmCoolingPlan planFilmCooling(const FilmCoolingOptions& opt) {
  const FilmCoolingGeometry& g = opt.geometry;
  const FilmCoolingConditions& c = opt.conditions;
  requirePositive("diameter", g.diameter);
  if (!(g.inclinationDeg >= 10 && g.inclinationDeg <= 90))
    throw Error("inclination", "must be between 10 and 90 degrees");
  requirePositive("length", g.lengthOverD);
  if (!(g.pitchOverD >= 1.5)) throw Error("pitch", "P/D must be at least 1.5 (holes of a row would overlap)");
  requirePositive("upstream", g.upstream);
  requirePositive("channel_height", g.channelHeight);
  requirePositive("plenum_height", g.plenumHeight);
  requirePositive("column_margin", g.columnMargin);
  requirePositive("plenum_margin", g.plenumMargin);
  if (!(g.exitFraction > 0 && g.exitFraction < 1)) throw Error("exit_fraction", "must lie between 0 and 1");
  requirePositive("test_length", g.testLength);
  if (!(g.downstream > g.testLength + 1))
    throw Error("downstream", "the outlet must lie at least 1 D beyond the test surface's end (test_length)");
  for (const auto& [f, v] : {std::pair<const char*, double>{"crossflow_total_temperature", c.crossflowTotalTemperature},
                             {"crossflow_total_pressure", c.crossflowTotalPressure},
                             {"plenum_total_temperature", c.plenumTotalTemperature},
                             {"plenum_total_pressure", c.plenumTotalPressure},
                             {"reynolds", c.reynolds},
                             {"turbulence_intensity", c.turbulenceIntensity},
                             {"viscosity_ratio", c.viscosityRatio}})
    requirePositive(f, v);
  if (!(c.plenumTotalTemperature < c.crossflowTotalTemperature))
    throw Error("plenum_total_temperature",
                "the coolant must be colder than the cross-flow (eq. 6 divides by the difference)");
  const FilmCoolingMesh& m = opt.mesh;
  if (!(m.cellsPerD >= 1)) throw Error("cells_per_d", "must be at least 1");
  if (m.channelCellsY < 2) throw Error("channel_cells_y", "must be at least 2");
  requirePositive("wall_grading", m.wallGrading);
  if (m.surfaceLevel < 0 || m.surfaceLevel > 6) throw Error("surface_level", "must be between 0 and 6");
  if (m.featureLevel < 0 || m.featureLevel > 6) throw Error("feature_level", "must be between 0 and 6");
  if (m.jetLevel < 0 || m.jetLevel > 6) throw Error("jet_level", "must be between 0 and 6");
  if (m.nearLevel < 0 || m.nearLevel > 6) throw Error("near_level", "must be between 0 and 6");
  requirePositive("near_length", m.nearLength);
  requirePositive("near_height", m.nearHeight);
  if (m.lateralSplits < 0 || m.lateralSplits > 2) throw Error("lateral_splits", "must be 0, 1 or 2");
  requirePositive("lateral_length", m.lateralLength);
  requirePositive("lateral_height", m.lateralHeight);
  requirePositive("lateral_width", m.lateralWidth);
  if (m.holeLayers < 0 || m.holeLayers > 20) throw Error("hole_layers", "must be between 0 and 20");
  if (opt.iterations < 1) throw Error("iterations", "must be at least 1");
  if (opt.minIterations < 0) throw Error("min_iterations", "must not be negative");
  if (opt.warmMinIterations < 0) throw Error("warm_min_iterations", "must not be negative");
  if (opt.averageWindow < 1) throw Error("average", "must be at least 1");
  if (opt.np < 1) throw Error("np", "must be at least 1");
  if (!(opt.tolerance > 0)) throw Error("tolerance", "must be positive");
  if (!(opt.etaAbsoluteTolerance >= 0)) throw Error("eta_absolute_tolerance", "must not be negative");
  // 1 switches the drift check off: the half means never differ by more than the band.
  if (!(opt.drift > 0) || !(opt.drift <= 1)) throw Error("drift", "must be in (0, 1]");
  if (!(opt.swing >= 1) || !(opt.swing <= 10)) throw Error("swing", "must be between 1 and 10");
  if (!(c.blowingRatio >= 0) || !std::isfinite(c.blowingRatio))
    throw Error("blowing_ratio", "must be a positive number (or 0: the plenum pressure as given)");
  if (!(opt.blowingRatioTolerance > 0) || !(opt.blowingRatioTolerance < 1))
    throw Error("blowing_ratio_tolerance", "must lie between 0 and 1");
  if (opt.maxPressureCorrections < 0 || opt.maxPressureCorrections > 20)
    throw Error("max_pressure_corrections", "must be between 0 and 20");

  FilmCoolingPlan p;
  const double D = g.diameter, a = g.inclinationDeg * kPi / 180;
  p.D = D;
  p.sinA = std::sin(a);
  p.cosA = std::cos(a);
  p.t = g.lengthOverD * D * p.sinA;
  p.xTrailing = 0.5 * D / p.sinA;
  const double xInlet = -g.lengthOverD * D * p.cosA;  // the hole's inlet centre on y = -t
  p.colA = xInlet - p.xTrailing - g.columnMargin * D;
  p.colB = p.xTrailing + g.columnMargin * D;
  p.x0 = std::min(-g.upstream * D, p.colA - (g.plenumMargin + 1) * D);
  p.x1 = p.xTrailing + g.downstream * D;
  p.xTestEnd = p.xTrailing + g.testLength * D;
  if (!(p.xTestEnd > p.colB)) throw Error("test_length", "the test surface must reach beyond the hole's column");
  p.halfPitch = 0.5 * g.pitchOverD * D;
  p.height = g.channelHeight * D;
  p.plenumDepth = g.plenumHeight * D;

  // Mainstream: isentropic from the cross-flow totals to the Mach number whose rho U D / mu is Re.
  const double R = kGasConstantAir, gm = kGammaAir;
  auto state = [&](double mach, double& T, double& pr, double& rho, double& U) {
    T = c.crossflowTotalTemperature / (1 + 0.5 * (gm - 1) * mach * mach);
    pr = c.crossflowTotalPressure * std::pow(T / c.crossflowTotalTemperature, gm / (gm - 1));
    rho = pr / (R * T);
    U = mach * std::sqrt(gm * R * T);
  };
  auto reynolds = [&](double mach) {
    double T, pr, rho, U;
    state(mach, T, pr, rho, U);
    return rho * U * D / sutherlandViscosity(T);
  };
  double lo = 1e-6, hi = 0.95;
  if (reynolds(hi) < c.reynolds)
    throw Error("reynolds", "too high for this diameter and pressure: the mainstream would be transonic");
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (reynolds(mid) < c.reynolds ? lo : hi) = mid;
  }
  p.machInf = 0.5 * (lo + hi);
  state(p.machInf, p.tInf, p.pInf, p.rhoInf, p.uInf);
  p.muInf = sutherlandViscosity(p.tInf);

  if (!(c.plenumTotalPressure > p.pInf))
    throw Error("plenum_total_pressure",
                "is below the mainstream's static pressure (" + std::to_string(p.pInf) + " Pa): no coolant would flow");
  const double tJet = c.plenumTotalTemperature * std::pow(p.pInf / c.plenumTotalPressure, (gm - 1) / gm);
  p.uJetIdeal = std::sqrt(2 * kCpAir * (c.plenumTotalTemperature - tJet));
  p.rhoJetIdeal = p.pInf / (R * tJet);
  p.massFlowIdeal = p.rhoJetIdeal * p.uJetIdeal * 0.125 * kPi * D * D;
  planOutlet(p, c);

  const double rhoPlenum = c.plenumTotalPressure / (R * c.plenumTotalTemperature);
  p.plenumInletVelocity = p.massFlowIdeal / (rhoPlenum * (p.colB - p.colA + 2 * g.plenumMargin * D) * p.halfPitch);

  // Background blocks: cells of about D / cellsPerD in x and z; the plenum at twice that in y.
  p.h = D / m.cellsPerD;
  const double xs[5] = {p.x0, p.colA, p.colB, p.xTestEnd, p.x1};
  for (int i = 0; i < 4; ++i) p.cellsX[i] = std::max(1, int(std::lround((xs[i + 1] - xs[i]) / p.h)));
  p.cellsZ = std::max(1, int(std::lround(p.halfPitch / p.h)));
  p.cellsYChannel = m.channelCellsY;
  p.wallGradingY = m.wallGrading;  // blockMesh: last / first cell, from the plate (y = 0) to the top
  p.cellsYColumn = std::max(2, int(std::lround(p.t / p.h)));
  // The plenum reaches beyond the column, so the plate's faces continue past the column's sides on both
  // sides of the plate: where the plenum was as wide as the column, the plate's bottom face met the column's
  // side walls and snapping left faces of skewness 11-17 in that corner.
  p.plenumA = p.colA - g.plenumMargin * D;
  p.plenumB = p.colB + g.plenumMargin * D;
  // The blocks share one lattice of x breaks, which must ascend: the plenum ends before the test surface.
  if (!(p.plenumB < p.xTestEnd))
    throw Error("plenum_margin",
                "the plenum must end before the test surface does (shorten it or lengthen test_length)");
  p.cellsXPlenum[0] = std::max(1, int(std::lround((p.colA - p.plenumA) / (2 * p.h))));
  p.cellsXPlenum[1] = std::max(1, int(std::lround((p.plenumB - p.colB) / (2 * p.h))));
  p.cellsYPlenum = std::max(2, int(std::lround(p.plenumDepth / (2 * p.h))));
  return p;
}

namespace {
// The mass flux of a jet from the plenum's totals expanded isentropically to the outlet pressure pInf, with
// discharge coefficient cd, against the mainstream's rho U (the blowing ratio's denominator).
struct JetFlux {
  FilmCoolingPlan p;
  double T0 = 0;
  explicit JetFlux(const FilmCoolingOptions& opt) : T0(opt.conditions.plenumTotalTemperature) {
    FilmCoolingOptions o = opt;
    o.conditions.plenumTotalPressure = 2 * o.conditions.crossflowTotalPressure;  // plan needs a flowing jet
    p = planFilmCooling(o);
  }
  double mainstream() const { return p.rhoInf * p.uInf; }
  double choke() const { return p.pInf * std::pow(0.5 * (kGammaAir + 1), kGammaAir / (kGammaAir - 1)); }
  double operator()(double p0, double cd) const {  // below the choking ratio
    const double T = T0 * std::pow(p.pInf / p0, (kGammaAir - 1) / kGammaAir);
    return cd * p.pInf / (kGasConstantAir * T) * std::sqrt(2 * kCpAir * std::max(0.0, T0 - T));
  }
};
}  // namespace

double plenumPressureForBlowingRatio(const FilmCoolingOptions& opt, double blowingRatio, double cd) {
  if (!(blowingRatio > 0) || !std::isfinite(blowingRatio)) throw Error("blowing_ratio", "must be a positive number");
  requirePositive("discharge_coefficient", cd);
  const JetFlux flux(opt);
  const double gInf = flux.mainstream(), pChoke = flux.choke();
  if (flux(pChoke, cd) < blowingRatio * gInf)
    throw Error("blowing_ratio",
                "too high: the jet would choke (M at most " + std::to_string(flux(pChoke, cd) / gInf) + ")");
  double lo = flux.p.pInf, hi = pChoke;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (flux(mid, cd) < blowingRatio * gInf ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double idealBlowingRatio(const FilmCoolingOptions& opt, double p0) {
  const JetFlux flux(opt);
  return flux(std::min(p0, flux.choke()), 1.0) / flux.mainstream();
}

TriMesh filmCoolingPlatePiece(const TriMesh& hole, const FilmCoolingPlan& p, int voxelsPerD) {
  if (hole.empty()) throw Error("hole", "the hole shape has no triangles");
  const BBox hb = hole.bounds();
  // The hole must cross both faces of the plate, and inside the column: otherwise the plenum and the
  // channel are not joined, or the hole leaves the mesh.
  if (!(hb.lo.y < -p.t && hb.hi.y > 0))
    throw Error("hole", "the hole shape does not cross the plate (it must reach below y = " + std::to_string(-p.t) +
                            " and above y = 0)");
  const double h = p.D / voxelsPerD;
  // The piece reaches four voxels beyond the column in x and z, so the rounded edges of its box lie
  // outside the mesh; its top and bottom faces are the plate's (exact planes of the distance field).
  const double m = 4 * h;
  const Vec3 lo{p.colA - m, -p.t, -p.halfPitch - m}, hi{p.colB + m, 0, p.halfPitch + m};
  const Solid box = Solid::box(hi - lo).translated((lo + hi) * 0.5);
  const Solid piece = box - Solid::mesh(hole, "hole");
  LatticeOptions lat;
  lat.voxel = h;
  SdfGrid grid = makeLattice(BBox(lo, hi).padded(3 * h), lat);
  rasteriseSolid(piece, grid);
  // The hole must stay inside the column: the column's sides (x = colA, colB) and the half-pitch plane are
  // not walls of the flow, and the background mesh has no plate cells beyond them. Samples on those planes
  // inside the plate must all be plate.
  const int ny = std::max(2, int(std::ceil(p.t / h)));
  auto leaves = [&](const Vec3& q) { return grid.sample(q) >= 0; };
  for (int j = 0; j < ny; ++j) {
    const double y = -p.t + (j + 0.5) * p.t / ny;
    for (double z = 0; z <= p.halfPitch; z += 0.5 * h)
      if (leaves({p.colA, y, z}) || leaves({p.colB, y, z}))
        throw Error("hole", "the hole shape leaves the hole's column inside the plate (x from " +
                                std::to_string(p.colA) + " to " + std::to_string(p.colB) + " m)");
    for (double x = p.colA; x <= p.colB; x += 0.5 * h)
      if (leaves({x, y, p.halfPitch}))
        throw Error("hole", "the hole shape reaches the half-pitch plane z = " + std::to_string(p.halfPitch) +
                                " m (it would merge with the next hole of the row)");
  }
  TriMesh out = extractSurface(grid);
  if (out.empty()) throw Error("hole", "the plate piece around the hole came out empty");
  return out;
}

}  // namespace lm
