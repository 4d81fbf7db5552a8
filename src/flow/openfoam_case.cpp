// OpenFOAM case generation for external-aerodynamics drag: domain from the body, dictionaries, Allrun.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "foam_files.h"
#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/openfoam.h"

namespace lm {

namespace fs = std::filesystem;

double frontalArea(const TriMesh& mesh, int pixels) {
  const BBox b = mesh.bounds();
  if (mesh.empty() || b.empty()) return 0;
  const double ey = b.size().y, ez = b.size().z, ext = std::max(ey, ez);
  if (!(ext > 0)) return 0;
  const double h = ext / pixels;
  const int ny = std::max(1, int(std::ceil(ey / h))), nz = std::max(1, int(std::ceil(ez / h)));
  std::vector<uint8_t> cover(size_t(ny) * nz, 0);
  // Each triangle's shadow on the y-z plane covers the pixels whose centres lie inside it.
  for (const auto& t : mesh.triangles) {
    double py[3], pz[3];
    for (int c = 0; c < 3; ++c) {
      py[c] = (mesh.vertices[size_t(t[c])].y - b.lo.y) / h - 0.5;  // pixel-centre coordinates
      pz[c] = (mesh.vertices[size_t(t[c])].z - b.lo.z) / h - 0.5;
    }
    const double area2 = (py[1] - py[0]) * (pz[2] - pz[0]) - (py[2] - py[0]) * (pz[1] - pz[0]);
    if (area2 == 0) continue;
    const int j0 = std::max(0, int(std::ceil(std::min({py[0], py[1], py[2]})))),
              j1 = std::min(ny - 1, int(std::floor(std::max({py[0], py[1], py[2]})))),
              k0 = std::max(0, int(std::ceil(std::min({pz[0], pz[1], pz[2]})))),
              k1 = std::min(nz - 1, int(std::floor(std::max({pz[0], pz[1], pz[2]}))));
    const double s = area2 > 0 ? 1.0 : -1.0;
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j) {
        bool in = true;
        for (int e = 0; e < 3 && in; ++e) {
          const int f = (e + 1) % 3;
          const double w = s * ((py[f] - py[e]) * (k - pz[e]) - (pz[f] - pz[e]) * (j - py[e]));
          in = w >= 0;
        }
        if (in) cover[size_t(k) * ny + j] = 1;
      }
  }
  size_t n = 0;
  for (uint8_t c : cover) n += c;
  return double(n) * h * h;
}

void checkOpenFoamOptions(const OpenFoamOptions& opt) {
  // The field names are the evaluator spec's (src/flow/evaluation_json.cpp), so every front end can map
  // them to its own spelling.
  if (!(opt.re > 0)) throw Error("re", "the Reynolds number must be positive");
  if (opt.iterations < 1) throw Error("iterations", "must be at least 1");
  if (opt.np < 1) throw Error("np", "must be at least 1");
  // snappyHexMesh finds the surface from the background cells' centres: with fewer than 2 across the body
  // it misses it and refines nothing.
  if (!(opt.backgroundCells >= 2)) throw Error("background_cells", "must be at least 2 cells across the body");
  if (opt.averageWindow < 1) throw Error("average_window", "must be at least 1 iteration");
  if (!(opt.cdTolerance > 0)) throw Error("cd_tolerance", "must be positive");
  // 1 switches the drift check off: the half means never differ by more than the band.
  if (!(opt.cdDrift > 0) || !(opt.cdDrift <= 1)) throw Error("cd_drift", "must be in (0, 1]");
  if (opt.minIterations < 0) throw Error("min_iterations", "must not be negative");
  if (opt.warmMinIterations < 0) throw Error("warm_min_iterations", "must not be negative");
  if (opt.placements < 1 || opt.placements > 64) throw Error("placements", "must be between 1 and 64");
  if (opt.featureAngle < 0 || opt.featureAngle > 180) throw Error("feature_angle", "must be between 0 and 180 degrees");
  if (opt.surfaceLevel < 0) throw Error("surface_level", "must not be negative");
  if (opt.wakeLevel < 0) throw Error("wake_level", "must not be negative");
  if (opt.layers < 0) throw Error("layers", "must not be negative");
  if (!(opt.domain.upstream > 0)) throw Error("domain.upstream", "must be positive");
  if (!(opt.domain.downstream > 0)) throw Error("domain.downstream", "must be positive");
  if (!(opt.domain.lateral > 0)) throw Error("domain.lateral", "must be positive");
  // The pipeline's remaining time would be negative from the start: every evaluation a timeout.
  if (!(opt.timeoutSeconds > 0)) throw Error("timeout_seconds", "must be positive");
}

CasePlan planCase(const TriMesh& body, const OpenFoamOptions& opt) {
  if (body.empty()) throw Error("body", "the shape has no triangles");
  checkOpenFoamOptions(opt);
  CasePlan p;
  p.body = body.bounds();
  const Vec3 s = p.body.size();
  p.bodySize = p.body.maxExtent();
  if (!(p.bodySize > 0)) throw Error("body", "the shape has zero size");
  p.frontalArea = frontalArea(body);
  p.refArea = opt.refArea > 0 ? opt.refArea : p.frontalArea;
  p.refLength = opt.refLength > 0 ? opt.refLength : std::max(s.y, s.z);
  if (!(p.refArea > 0) || !(p.refLength > 0))
    throw Error("body", "the shape has no frontal area (flat in y or z); give the reference area and length");
  p.nu = 1.0 * p.refLength / opt.re;
  const double L = p.bodySize, h = L / opt.backgroundCells;
  p.backgroundCell = h;
  const DomainOptions& d = opt.domain;
  const Vec3 m = opt.meshOffset;
  // The mesh offset moves the inlet (and with it, whole cells from it, every cell face in x) and the side
  // walls; the outlet stays at least `downstream` behind the body (the last cell grows the box).
  Vec3 lo{p.body.lo.x - d.upstream * L + m.x, p.body.lo.y - d.lateral * L, p.body.lo.z - d.lateral * L};
  Vec3 hi{p.body.hi.x + d.downstream * L, p.body.hi.y + d.lateral * L, p.body.hi.z + d.lateral * L};
  // Whole cubic cells: grow the box symmetrically in y and z, at the outlet in x.
  for (int a = 0; a < 3; ++a) {
    const double len = hi[a] - lo[a];
    p.cells[a] = std::max(1, int(std::ceil(len / h - 1e-9)));
    const double extra = p.cells[a] * h - len;
    if (a == 0) {
      hi[a] += extra;
    } else {
      lo[a] += m[a] - extra / 2;
      hi[a] += m[a] + extra / 2;
    }
  }
  p.domain = BBox(lo, hi);
  p.blockage = p.frontalArea / ((hi.y - lo.y) * (hi.z - lo.z));
  // A point in the fluid: halfway up the upstream gap, off every cell face and refinement face.
  if (opt.locationInMesh) {
    p.locationInMesh = *opt.locationInMesh;
  } else {
    const Vec3 c = p.body.center();
    // Moved with the mesh, so it keeps its place among the cells.
    const double gap = p.body.lo.x - (lo.x - m.x);
    p.locationInMesh = {lo.x + 0.5 * gap + 0.1234 * h, c.y + m.y + 0.2718 * h, c.z + m.z + 0.3141 * h};
  }
  const double half = 0.5 * opt.wakeWidth * std::max(s.y, s.z);
  const Vec3 c = p.body.center();
  p.wakeBox = BBox({p.body.lo.x - 0.25 * L, c.y - half, c.z - half},
                   {std::min(hi.x, p.body.hi.x + opt.wakeLength * L), c.y + half, c.z + half});
  return p;
}

namespace {

using foam::header;
using foam::num;
using foam::vec;
using foam::writeScript;
using foam::writeText;

std::string blockMeshDict(const CasePlan& p) {
  const Vec3 lo = p.domain.lo, hi = p.domain.hi;
  std::ostringstream o;
  o << header("dictionary", "blockMeshDict", "system");
  o << "scale 1;\n\nvertices\n(\n";
  const Vec3 v[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                     {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  for (const Vec3& x : v) o << "    " << vec(x) << "\n";
  o << ");\n\nblocks\n(\n    hex (0 1 2 3 4 5 6 7) (" << p.cells[0] << " " << p.cells[1] << " " << p.cells[2]
    << ") simpleGrading (1 1 1)\n);\n\nedges\n(\n);\n\n";
  o << "boundary\n(\n"
       "    inlet\n    {\n        type patch;\n        faces ((0 4 7 3));\n    }\n"
       "    outlet\n    {\n        type patch;\n        faces ((1 2 6 5));\n    }\n"
       "    sides\n    {\n        type patch;\n        faces\n        (\n"
       "            (0 1 5 4)\n            (3 7 6 2)\n            (0 3 2 1)\n            (4 5 6 7)\n"
       "        );\n    }\n);\n\nmergePatchPairs\n(\n);\n";
  return o.str();
}

std::string surfaceFeatureExtractDict(const OpenFoamOptions& opt) {
  return header("dictionary", "surfaceFeatureExtractDict", "system") +
         "body.stl\n{\n    extractionMethod    extractFromSurface;\n    includedAngle       " +
         std::to_string(opt.featureAngle) +
         ";\n    geometricTestOnly   yes;\n    intersectionMethod  none;\n    writeObj            no;\n}\n";
}

std::string snappyHexMeshDict(const OpenFoamOptions& opt, const CasePlan& p) {
  const std::string lvl = std::to_string(opt.surfaceLevel);
  std::ostringstream o;
  o << header("dictionary", "snappyHexMeshDict", "system");
  o << "castellatedMesh true;\nsnap            true;\naddLayers       " << (opt.layers > 0 ? "true" : "false")
    << ";\n\n";
  o << "geometry\n{\n    body.stl\n    {\n        type triSurfaceMesh;\n        name body;\n    }\n"
    << "    wake\n    {\n        type searchableBox;\n        min " << vec(p.wakeBox.lo) << ";\n        max "
    << vec(p.wakeBox.hi) << ";\n    }\n}\n\n";
  o << "castellatedMeshControls\n{\n"
       "    maxLocalCells 2000000;\n    maxGlobalCells 8000000;\n    minRefinementCells 10;\n"
       "    maxLoadUnbalance 0.10;\n    nCellsBetweenLevels 3;\n\n"
       "    features\n    (\n        {\n            file \"body.eMesh\";\n            level "
    << lvl << ";\n        }\n    );\n\n"
    << "    refinementSurfaces\n    {\n        body\n        {\n            level (" << lvl << " " << lvl
    << ");\n            patchInfo\n            {\n                type wall;\n            }\n        }\n    }\n\n"
    << "    resolveFeatureAngle 30;\n\n"
    << "    refinementRegions\n    {\n        wake\n        {\n            mode inside;\n            levels ((1e15 "
    << opt.wakeLevel << "));\n        }\n    }\n\n"
    << "    locationInMesh " << vec(p.locationInMesh) << ";\n    allowFreeStandingZoneFaces true;\n}\n\n";
  o << "snapControls\n{\n    nSmoothPatch 3;\n    tolerance 2.0;\n    nSolveIter 50;\n    nRelaxIter 5;\n"
       "    nFeatureSnapIter 10;\n    implicitFeatureSnap false;\n    explicitFeatureSnap true;\n"
       "    multiRegionFeatureSnap false;\n}\n\n";
  o << "addLayersControls\n{\n    relativeSizes true;\n    layers\n    {\n        \"body.*\"\n        {\n"
       "            nSurfaceLayers "
    << std::max(opt.layers, 0) << ";\n        }\n    }\n"
    << "    expansionRatio " << num(opt.layerExpansion) << ";\n    finalLayerThickness " << num(opt.finalLayerThickness)
    << ";\n"
    << "    minThickness 0.1;\n    nGrow 0;\n    featureAngle 130;\n    slipFeatureAngle 30;\n    nRelaxIter 3;\n"
       "    nSmoothSurfaceNormals 1;\n    nSmoothNormals 3;\n    nSmoothThickness 10;\n"
       "    maxFaceThicknessRatio 0.5;\n    maxThicknessToMedialRatio 0.3;\n    minMedialAxisAngle 90;\n"
       "    nBufferCellsNoExtrude 0;\n    nLayerIter 50;\n"
    // relaxedLayerQuality: layers are checked against the relaxed quality from the first iteration: with
    // the snapping's minTetQuality 1e-15 a few layer cells on a marching-cubes STL fail the
    // face-decomposition tet test and snappyHexMesh thins the layers around them, so coverage was 63-88 %
    // on some frames and moved with a sub-cell shift of the same shape (docs/FLOW.md, "Repeatability": the
    // demo's best shape 78 %, 100 % relaxed). Snapping keeps the strict value; checkMesh still has to pass.
    << (opt.relaxedLayerQuality ? "    nRelaxedIter 0;\n" : "") << "}\n\n";
  // Quality settings inline: #includeEtc "caseDicts/meshQualityDict" fails with Debian's package.
  o << foam::snappyQualityControls(1e-13, opt.relaxedLayerQuality ? "        minTetQuality -1e30;\n" : "")
    << "writeFlags\n(\n    scalarLevels\n    layerSets\n    layerFields\n);\n\nmergeTolerance 1e-6;\n";
  return o.str();
}

}  // namespace

// Also used by the runner to continue a run to a later end time.
std::string openfoamControlDict(const OpenFoamOptions& opt, const CasePlan& p, int endTime) {
  std::ostringstream o;
  o << header("dictionary", "controlDict", "system");
  o << foam::controlDictTimes("simpleFoam", endTime,
                              opt.stopWhenConverged ? foam::solutionWriteInterval(endTime) : endTime);
  // Lines along the four side walls, a quarter of a background cell inside, from the body to the outlet:
  // the velocity deficit there tells whether the wake reaches the walls (sizeDomain).
  const double in = 0.25 * p.backgroundCell;
  const Vec3 c = p.body.center();
  const double x0 = p.body.lo.x, x1 = p.domain.hi.x - in;
  const BBox& d = p.domain;
  struct Line {
    const char* name;
    Vec3 a, b;
  } lines[4] = {{"yMin", {x0, d.lo.y + in, c.z}, {x1, d.lo.y + in, c.z}},
                {"yMax", {x0, d.hi.y - in, c.z}, {x1, d.hi.y - in, c.z}},
                {"zMin", {x0, c.y, d.lo.z + in}, {x1, c.y, d.lo.z + in}},
                {"zMax", {x0, c.y, d.hi.z - in}, {x1, c.y, d.hi.z - in}}};
  o << "functions\n{\n    forceCoeffs\n    {\n        type            forceCoeffs;\n"
    << "        libs            (\"libforces.so\");\n        writeControl    timeStep;\n        writeInterval   1;\n"
    << "        log             false;\n        patches         (\"body.*\");\n        rho             rhoInf;\n"
    << "        rhoInf          1;\n        CofR            " << vec(c) << ";\n"
    << "        liftDir         (0 0 1);\n        dragDir         (1 0 0);\n        pitchAxis       (0 1 0);\n"
    << "        magUInf         1;\n        lRef            " << num(p.refLength) << ";\n        Aref            "
    << num(p.refArea) << ";\n    }\n\n";
  o << "    wallSamples\n    {\n        type            sets;\n        libs            (\"libsampling.so\");\n"
    << "        writeControl    writeTime;\n        interpolationScheme cellPoint;\n        setFormat       raw;\n"
    << "        fields          (U);\n        sets\n        (\n";
  for (const Line& l : lines)
    o << "            " << l.name << "\n            {\n                type    uniform;\n                axis    xyz;\n"
      << "                start   " << vec(l.a) << ";\n                end     " << vec(l.b)
      << ";\n                nPoints 100;\n            }\n";
  o << "        );\n    }\n}\n";
  return o.str();
}

namespace {

std::string fvSchemes(const OpenFoamOptions& opt) {
  std::string s = header("dictionary", "fvSchemes", "system");
  s += "ddtSchemes\n{\n    default         steadyState;\n}\n\n"
       "gradSchemes\n{\n    default         Gauss linear;\n    grad(U)         cellLimited Gauss linear 1;\n"
       "    grad(k)         cellLimited Gauss linear 1;\n    grad(omega)     cellLimited Gauss linear 1;\n}\n\n"
       "divSchemes\n{\n    default         none;\n    div(phi,U)      bounded Gauss linearUpwind grad(U);\n";
  if (!opt.laminar) s += "    div(phi,k)      bounded Gauss upwind;\n    div(phi,omega)  bounded Gauss upwind;\n";
  s += "    div((nuEff*dev2(T(grad(U))))) Gauss linear;\n}\n\n"
       "laplacianSchemes\n{\n    default         Gauss linear limited corrected 0.33;\n}\n\n"
       "interpolationSchemes\n{\n    default         linear;\n}\n\n"
       "snGradSchemes\n{\n    default         limited corrected 0.33;\n}\n\n"
       "wallDist\n{\n    method          meshWave;\n}\n";
  return s;
}

// SIMPLEC (`consistent yes`, p unrelaxed) or SIMPLE (p relaxed by relaxP); U, k and omega keep their factors
// either way, so where both converge they settle on the same Cd (docs/FLOW.md, "SIMPLEC on the drag case").
std::string fvSolution(const OpenFoamOptions& opt) {
  const std::string consistent = opt.simplec ? "yes" : "no", pRelax = opt.simplec ? "1" : num(opt.relaxP);
  std::string s = header("dictionary", "fvSolution", "system");
  s += "solvers\n{\n    p\n    {\n        solver          GAMG;\n        smoother        GaussSeidel;\n"
       "        tolerance       1e-7;\n        relTol          0.1;\n    }\n\n"
       "    \"(U|k|omega)\"\n    {\n        solver          smoothSolver;\n        smoother        symGaussSeidel;\n"
       "        tolerance       1e-8;\n        relTol          0.1;\n    }\n}\n\n"
       "SIMPLE\n{\n    nNonOrthogonalCorrectors 1;\n    consistent      " +
       consistent +
       ";\n}\n\n"
       "relaxationFactors\n{\n    fields\n    {\n        p               " +
       pRelax + ";\n    }\n    equations\n    {\n        U               " + num(opt.relaxU) +
       ";\n        \"(k|omega)\"       " + num(opt.relaxTurbulence) + ";\n    }\n}\n";
  return s;
}

std::string decomposeParDict(const OpenFoamOptions& opt) {
  // scotch is a stub in Debian's build: hierarchical along the flow.
  return header("dictionary", "decomposeParDict", "system") + "numberOfSubdomains " + std::to_string(opt.np) +
         ";\n\nmethod          hierarchical;\n\ncoeffs\n{\n    n               (" + std::to_string(opt.np) +
         " 1 1);\n    order           xyz;\n}\n\nhierarchicalCoeffs\n{\n    n               (" +
         std::to_string(opt.np) + " 1 1);\n    order           xyz;\n}\n";
}

// One field file of 0.orig with its boundary conditions.
std::string field(const std::string& cls, const std::string& name, const std::string& dims, const std::string& internal,
                  const std::string& inlet, const std::string& outlet, const std::string& sides,
                  const std::string& body) {
  return header(cls, name, "0") + "dimensions      " + dims + ";\n\ninternalField   " + internal +
         ";\n\nboundaryField\n{\n    inlet\n    {\n" + inlet + "    }\n    outlet\n    {\n" + outlet +
         "    }\n    sides\n    {\n" + sides + "    }\n    \"body.*\"\n    {\n" + body + "    }\n}\n";
}

}  // namespace

void writeCase(const std::string& dir, const TriMesh& body, const OpenFoamOptions& opt, const CasePlan& p) {
  const fs::path d(dir);
  std::error_code ec;
  for (const char* sub : {"system", "constant/triSurface", "0.orig"}) fs::create_directories(d / sub, ec);
  if (ec) throw Error(dir, "cannot create the case folder: " + ec.message());
  writeStl((d / "constant/triSurface/body.stl").string(), body);
  writeText(d / "system/blockMeshDict", blockMeshDict(p));
  writeText(d / "system/surfaceFeatureExtractDict", surfaceFeatureExtractDict(opt));
  writeText(d / "system/snappyHexMeshDict", snappyHexMeshDict(opt, p));
  writeText(d / "system/controlDict", openfoamControlDict(opt, p, opt.iterations));
  writeText(d / "system/fvSchemes", fvSchemes(opt));
  writeText(d / "system/fvSolution", fvSolution(opt));
  writeText(d / "system/decomposeParDict", decomposeParDict(opt));
  writeText(d / "constant/transportProperties", header("dictionary", "transportProperties", "constant") +
                                                    "transportModel  Newtonian;\n\nnu              " + num(p.nu) +
                                                    ";\n");
  writeText(d / "constant/turbulenceProperties",
            header("dictionary", "turbulenceProperties", "constant") +
                (opt.laminar ? std::string("simulationType  laminar;\n")
                             : std::string("simulationType  RAS;\n\nRAS\n{\n    RASModel        kOmegaSST;\n"
                                           "    turbulence      on;\n    printCoeffs     on;\n}\n")));

  const std::string slip = "        type            slip;\n";
  const std::string zeroGrad = "        type            zeroGradient;\n";
  writeText(d / "0.orig/U", field("volVectorField", "U", "[0 1 -1 0 0 0 0]", "uniform (1 0 0)",
                                  "        type            fixedValue;\n        value           uniform (1 0 0);\n",
                                  "        type            inletOutlet;\n        inletValue      uniform (0 0 0);\n"
                                  "        value           uniform (1 0 0);\n",
                                  slip, "        type            noSlip;\n"));
  writeText(d / "0.orig/p",
            field("volScalarField", "p", "[0 2 -2 0 0 0 0]", "uniform 0", zeroGrad,
                  "        type            fixedValue;\n        value           uniform 0;\n", slip, zeroGrad));
  // Turbulence at the inlet: k from the intensity, omega from the viscosity ratio nut/nu.
  const double k = 1.5 * opt.turbulenceIntensity * opt.turbulenceIntensity;
  const double omega = k / (p.nu * opt.viscosityRatio);
  auto inletOutlet = [](double v) {
    return "        type            inletOutlet;\n        inletValue      uniform " + num(v) +
           ";\n        value           uniform " + num(v) + ";\n";
  };
  auto fixed = [](double v) {
    return "        type            fixedValue;\n        value           uniform " + num(v) + ";\n";
  };
  // Written for laminar runs too (ignored there), so switching the model is one line in turbulenceProperties.
  writeText(d / "0.orig/k",
            field("volScalarField", "k", "[0 2 -2 0 0 0 0]", "uniform " + num(k), fixed(k), inletOutlet(k), slip,
                  "        type            kqRWallFunction;\n        value           uniform " + num(k) + ";\n"));
  writeText(
      d / "0.orig/omega",
      field("volScalarField", "omega", "[0 0 -1 0 0 0 0]", "uniform " + num(omega), fixed(omega), inletOutlet(omega),
            slip, "        type            omegaWallFunction;\n        value           uniform " + num(omega) + ";\n"));
  const std::string calc = "        type            calculated;\n        value           uniform 0;\n";
  writeText(d / "0.orig/nut",
            field("volScalarField", "nut", "[0 2 -1 0 0 0 0]", "uniform 0", calc, calc, calc,
                  "        type            nutUSpaldingWallFunction;\n        value           uniform 0;\n"));
  writeScript(d / "Allrun",
              foam::allrunScript("case", "postProcessing/forceCoeffs/*/coefficient.dat",
                                 {"blockMesh", "surfaceFeatureExtract", "snappyHexMesh -overwrite", "checkMesh"}, {},
                                 "simpleFoam"));
  writeScript(d / "Allclean", foam::allcleanScript("constant/triSurface/body.eMesh"));

  nlohmann::json j;
  j["re"] = opt.re;
  j["laminar"] = opt.laminar;
  j["nu"] = p.nu;
  j["ref_area"] = p.refArea;
  j["ref_length"] = p.refLength;
  j["frontal_area"] = p.frontalArea;
  j["body_size"] = p.bodySize;
  j["body_bounds"] = {{p.body.lo.x, p.body.lo.y, p.body.lo.z}, {p.body.hi.x, p.body.hi.y, p.body.hi.z}};
  j["domain_bounds"] = {{p.domain.lo.x, p.domain.lo.y, p.domain.lo.z}, {p.domain.hi.x, p.domain.hi.y, p.domain.hi.z}};
  j["domain_multiples"] = {
      {"upstream", opt.domain.upstream}, {"downstream", opt.domain.downstream}, {"lateral", opt.domain.lateral}};
  j["background_cells"] = {p.cells[0], p.cells[1], p.cells[2]};
  j["background_cell"] = p.backgroundCell;
  j["surface_level"] = opt.surfaceLevel;
  j["wake_level"] = opt.wakeLevel;
  j["layers"] = opt.layers;
  j["iterations"] = opt.iterations;
  j["stop_when_converged"] = opt.stopWhenConverged;
  j["min_iterations"] = opt.minIterations;
  j["warm_min_iterations"] = opt.warmMinIterations;
  j["simplec"] = opt.simplec;
  j["np"] = opt.np;
  j["blockage"] = p.blockage;
  j["location_in_mesh"] = {p.locationInMesh.x, p.locationInMesh.y, p.locationInMesh.z};
  j["mesh_offset"] = {opt.meshOffset.x, opt.meshOffset.y, opt.meshOffset.z};
  writeText(d / "levelmorph_case.json", j.dump(2) + "\n");
}

}  // namespace lm
