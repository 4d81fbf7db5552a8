// The film-cooling OpenFOAM case (rhoSimpleFoam, k-omega SST): blocks, snappyHexMesh, the test-surface
// patch, thermophysics, boundary conditions of table 2, the monitors the objectives are read from.
#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "foam_files.h"
#include "levelmorph/error.h"
#include "levelmorph/film_cooling.h"
#include "levelmorph/mesh_io.h"

namespace lm {

namespace fs = std::filesystem;
using foam::header;
using foam::num;
using foam::vec;

namespace {

// The monitored patches: each gets a mass-flux and an enthalpy-flux monitor (mass and energy balance).
const char* const kFlowPatches[] = {"crossflowInlet", "plenumInlet", "outlet"};
// Every wall of the domain: the plate on both sides, the hole (the snapped "plate" patch), the plenum.
const char* const kWalls = "\"(plate.*|plateUpstream|plateDownstream|testSurface|plenumWalls|columnSides)\"";
const char* const kSymmetry = "\"(symmetryCentre|symmetryPitch|top)\"";

// Blocks share vertices on a lattice of x, y and z breaks: four channel blocks along x (upstream, over
// the hole's column, over the test surface, downstream), the column through the plate, and three plenum
// blocks (upstream of the column, under it, downstream).
struct Blocks {
  std::vector<double> xs, ys, zs;
  std::map<int, int> index;  // lattice key -> vertex number
  std::vector<Vec3> vertices;
  int v(int i, int j, int k) {
    const int key = (i * 8 + j) * 2 + k;
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    index[key] = int(vertices.size());
    vertices.push_back({xs[size_t(i)], ys[size_t(j)], zs[size_t(k)]});
    return int(vertices.size()) - 1;
  }
  // The hex's eight vertices in OpenFOAM's order, from x break i0 to i1, y break j to j + 1.
  std::vector<int> hex(int i0, int i1, int j) {
    return {v(i0, j, 0), v(i1, j, 0), v(i1, j + 1, 0), v(i0, j + 1, 0),
            v(i0, j, 1), v(i1, j, 1), v(i1, j + 1, 1), v(i0, j + 1, 1)};
  }
};

// A hex's face by OpenFOAM's local numbering: 0 x-min, 1 x-max, 2 y-min, 3 y-max, 4 z-min, 5 z-max.
std::string face(const std::vector<int>& h, int f) {
  static const int local[6][4] = {{0, 4, 7, 3}, {1, 2, 6, 5}, {0, 1, 5, 4}, {3, 7, 6, 2}, {0, 3, 2, 1}, {4, 5, 6, 7}};
  std::ostringstream o;
  o << "(" << h[local[f][0]] << " " << h[local[f][1]] << " " << h[local[f][2]] << " " << h[local[f][3]] << ")";
  return o.str();
}

std::string blockMeshDict(const FilmCoolingPlan& p) {
  // x breaks: 0 inlet, 1 plenum start, 2 column start, 3 column end, 4 plenum end, 5 test end, 6 outlet.
  Blocks b{{p.x0, p.plenumA, p.colA, p.colB, p.plenumB, p.xTestEnd, p.x1},
           {-p.t - p.plenumDepth, -p.t, 0, p.height},
           {0, p.halfPitch},
           {},
           {}};
  const int chX[5] = {0, 2, 3, 5, 6};
  std::vector<std::vector<int>> channel;
  for (int i = 0; i < 4; ++i) channel.push_back(b.hex(chX[i], chX[i + 1], 2));
  const std::vector<int> column = b.hex(2, 3, 1);
  const std::vector<std::vector<int>> plenum = {b.hex(1, 2, 0), b.hex(2, 3, 0), b.hex(3, 4, 0)};
  std::ostringstream blocks;
  auto block = [&](const std::vector<int>& h, int nx, int ny, double gradingY) {
    blocks << "    hex (";
    for (int k = 0; k < 8; ++k) blocks << (k ? " " : "") << h[size_t(k)];
    blocks << ") (" << nx << " " << ny << " " << p.cellsZ << ") simpleGrading (1 " << num(gradingY) << " 1)\n";
  };
  for (int i = 0; i < 4; ++i) block(channel[size_t(i)], p.cellsX[i], p.cellsYChannel, p.wallGradingY);
  block(column, p.cellsX[1], p.cellsYColumn, 1);
  block(plenum[0], p.cellsXPlenum[0], p.cellsYPlenum, 1);
  block(plenum[1], p.cellsX[1], p.cellsYPlenum, 1);
  block(plenum[2], p.cellsXPlenum[1], p.cellsYPlenum, 1);

  std::vector<std::vector<int>> all = channel;
  all.push_back(column);
  all.insert(all.end(), plenum.begin(), plenum.end());
  auto patch = [](const std::string& name, const std::string& type, const std::vector<std::string>& faces) {
    std::string s = "    " + name + "\n    {\n        type " + type + ";\n        faces\n        (\n";
    for (const auto& f : faces) s += "            " + f + "\n";
    return s + "        );\n    }\n";
  };
  std::vector<std::string> top, centre, pitch, inlet;
  for (const auto& h : channel) top.push_back(face(h, 3));
  for (const auto& h : plenum) inlet.push_back(face(h, 2));
  for (const auto& h : all) {
    centre.push_back(face(h, 4));
    pitch.push_back(face(h, 5));
  }
  std::ostringstream o;
  o << header("dictionary", "blockMeshDict", "system") << "scale 1;\n\nvertices\n(\n";
  for (const Vec3& x : b.vertices) o << "    " << vec(x) << "\n";
  o << ");\n\nblocks\n(\n" << blocks.str() << ");\n\nedges\n(\n);\n\nboundary\n(\n";
  o << patch("crossflowInlet", "patch", {face(channel[0], 0)}) << patch("outlet", "patch", {face(channel[3], 1)})
    << patch("plenumInlet", "patch", inlet) << patch("top", "symmetry", top)
    << patch("symmetryCentre", "symmetry", centre) << patch("symmetryPitch", "symmetry", pitch)
    << patch("plateUpstream", "wall", {face(channel[0], 2)})
    << patch("plateDownstream", "wall", {face(channel[2], 2), face(channel[3], 2)})
    << patch("plenumWalls", "wall", {face(plenum[0], 0), face(plenum[2], 1), face(plenum[0], 3), face(plenum[2], 3)})
    << patch("columnSides", "wall", {face(column, 0), face(column, 1)});
  o << ");\n\nmergePatchPairs\n(\n);\n";
  return o.str();
}

// How far upstream of the exit's centre the lateral split starts, in D: past the triangle parent's leading
// vertex (1.36 D), the exit that reaches farthest upstream.
constexpr double kLateralUpstream = 1.5;

// The lateral box's refinementRegions entry: the cells at `level` split `splits` more times in z only.
std::string lateralRegion(int level, int splits) {
  const std::string l = std::to_string(level);
  return "        lateral\n        {\n            mode inside;\n            levels ((1e15 0));\n"
         "            levelIncrement (" +
         l + " " + l + " (0 0 " + std::to_string(splits) + "));\n        }\n";
}

std::string snappyHexMeshDict(const FilmCoolingOptions& opt, const FilmCoolingPlan& p) {
  const FilmCoolingMesh& m = opt.mesh;
  const std::string lvl = std::to_string(m.surfaceLevel);
  const std::string featureLvl = std::to_string(std::max(m.surfaceLevel, m.featureLevel));
  // A point in the channel, off every cell face of any refinement level.
  const Vec3 inside{p.x0 + 0.4321 * (p.colA - p.x0) + 0.0123 * p.h, 0.6173 * p.height, 0.4567 * p.halfPitch};
  const Vec3 jetLo{p.colA, -p.t - 0.5 * p.D, -p.D},
      jetHi{p.xTrailing + m.jetLength * p.D, m.jetHeight * p.D, p.halfPitch + p.D};
  std::ostringstream o;
  o << header("dictionary", "snappyHexMeshDict", "system");
  o << "castellatedMesh true;\nsnap            true;\naddLayers       " << (m.holeLayers > 0 ? "true" : "false")
    << ";\n\ngeometry\n{\n    plate.stl\n    {\n        type triSurfaceMesh;\n        name plate;\n    }\n"
    << "    jet\n    {\n        type searchableBox;\n        min " << vec(jetLo) << ";\n        max " << vec(jetHi)
    << ";\n    }\n";
  const bool near = m.nearLevel > m.jetLevel;
  if (near) {
    const Vec3 nearHi{p.xTrailing + m.nearLength * p.D, m.nearHeight * p.D, p.halfPitch + p.D};
    o << "    near\n    {\n        type searchableBox;\n        min " << vec(jetLo) << ";\n        max " << vec(nearHi)
      << ";\n    }\n";
  }
  // The exit's near field split across the row (FilmCoolingMesh::lateralSplits): snappyHexMesh's directional
  // refinement, after all other refinement, of the cells at the near-field box's level.
  if (m.lateralSplits > 0) {
    // Past the half-pitch plane where the width reaches it, so that no cell there is left out by round-off.
    const double zHi = m.lateralWidth * p.D < p.halfPitch ? m.lateralWidth * p.D : p.halfPitch + p.D;
    const Vec3 latLo{-kLateralUpstream * p.D, 0, -p.D},
        latHi{p.xTrailing + m.lateralLength * p.D, m.lateralHeight * p.D, zHi};
    o << "    lateral\n    {\n        type searchableBox;\n        min " << vec(latLo) << ";\n        max "
      << vec(latHi) << ";\n    }\n";
  }
  o << "}\n\n";
  o << "castellatedMeshControls\n{\n    maxLocalCells 4000000;\n    maxGlobalCells 20000000;\n"
       "    minRefinementCells 0;\n    maxLoadUnbalance 0.10;\n    nCellsBetweenLevels 2;\n\n"
       "    features\n    (\n        {\n            file \"plate.eMesh\";\n            level "
    << featureLvl
    << ";\n        }\n    );\n\n    refinementSurfaces\n    {\n        plate\n        {\n            level (" << lvl
    << " " << lvl << ");\n            patchInfo\n            {\n                type wall;\n            }\n"
    << "        }\n    }\n\n    resolveFeatureAngle 30;\n\n    refinementRegions\n    {\n        jet\n        {\n"
    << "            mode inside;\n            levels ((1e15 " << m.jetLevel << "));\n        }\n"
    << (near ? "        near\n        {\n            mode inside;\n            levels ((1e15 " +
                   std::to_string(m.nearLevel) + "));\n        }\n"
             : std::string())
    << (m.lateralSplits > 0 ? lateralRegion(near ? m.nearLevel : m.jetLevel, m.lateralSplits) : std::string())
    << "    }\n\n"
    << "    locationInMesh " << vec(inside) << ";\n    allowFreeStandingZoneFaces true;\n}\n\n";
  o << "snapControls\n{\n    nSmoothPatch 3;\n    tolerance 2.0;\n    nSolveIter 50;\n    nRelaxIter 5;\n"
       "    nFeatureSnapIter 10;\n    implicitFeatureSnap false;\n    explicitFeatureSnap true;\n"
       "    multiRegionFeatureSnap false;\n}\n\n";
  o << "addLayersControls\n{\n    relativeSizes true;\n    layers\n    {\n        \"plate.*\"\n        {\n"
       "            nSurfaceLayers "
    << m.holeLayers << ";\n        }\n    }\n    expansionRatio 1.2;\n    finalLayerThickness 0.5;\n"
    << "    minThickness 0.1;\n    nGrow 0;\n    featureAngle 130;\n    slipFeatureAngle 30;\n    nRelaxIter 3;\n"
       "    nSmoothSurfaceNormals 1;\n    nSmoothNormals 3;\n    nSmoothThickness 10;\n"
       "    maxFaceThicknessRatio 0.5;\n    maxThicknessToMedialRatio 0.3;\n    minMedialAxisAngle 90;\n"
       "    nBufferCellsNoExtrude 0;\n    nLayerIter 50;\n}\n\n";
  o << foam::snappyQualityControls(1e-30) << "mergeTolerance 1e-6;\n";
  return o.str();
}

// The test surface (eq. 6 is averaged over it): every plate face on y = 0 from the round exit's trailing
// edge to x/D = testLength, whether blockMesh made it or snappyHexMesh cut it from the column.
std::string topoSetDict(const FilmCoolingPlan& p) {
  const double eps = 1e-3 * p.h;
  const Vec3 lo{p.xTrailing, -eps, -p.halfPitch}, hi{p.xTestEnd, eps, 2 * p.halfPitch};
  return header("dictionary", "topoSetDict", "system") +
         "actions\n(\n    {\n        name    testFaces;\n        type    faceSet;\n        action  new;\n"
         "        source  patchToFace;\n        sourceInfo\n        {\n            name "
         "\"(plate.*|plateDownstream)\";\n"
         "        }\n    }\n    {\n        name    testFaces;\n        type    faceSet;\n        action  subset;\n"
         "        source  boxToFace;\n        sourceInfo\n        {\n            box " +
         vec(lo) + " " + vec(hi) + ";\n        }\n    }\n);\n";
}

std::string createPatchDict() {
  return header("dictionary", "createPatchDict", "system") +
         "pointSync false;\n\npatches\n(\n    {\n        name testSurface;\n        patchInfo\n        {\n"
         "            type wall;\n        }\n        constructFrom set;\n        set testFaces;\n    }\n);\n";
}

std::string surfaceFeatureExtractDict() {
  return header("dictionary", "surfaceFeatureExtractDict", "system") +
         "plate.stl\n{\n    extractionMethod    extractFromSurface;\n    includedAngle       150;\n"
         "    geometricTestOnly   yes;\n    intersectionMethod  none;\n    writeObj            no;\n}\n";
}

// The objectives' histories come from these, one line per iteration: the area-averaged wall temperature
// of the test surface, and per inlet and outlet the mass flux and the flux of cp T + |U|^2 / 2. The plate
// upstream of the hole gives the wall's reading where no coolant reaches (docs/FLOW.md, "The adiabatic
// wall's temperature and the eta bound").
std::string controlDict(int endTime) {
  std::ostringstream o;
  o << header("dictionary", "controlDict", "system");
  o << foam::controlDictTimes("rhoSimpleFoam", endTime, foam::solutionWriteInterval(endTime)) << "functions\n{\n";
  const std::string common =
      "        type            surfaceFieldValue;\n        libs            (\"libfieldFunctionObjects.so\");\n"
      "        writeControl    timeStep;\n        writeInterval   1;\n        log             false;\n"
      "        writeFields     false;\n        regionType      patch;\n";
  o << "    wallTemperature\n    {\n"
    << common
    << "        name            testSurface;\n        operation       areaAverage;\n        fields          (T);\n"
       "    }\n";
  o << "    upstreamWallTemperature\n    {\n"
    << common
    << "        name            plateUpstream;\n        operation       areaAverage;\n        fields          (T);\n"
       "    }\n";
  o << "    kineticEnergy\n    {\n        type            magSqr;\n        libs            "
       "(\"libfieldFunctionObjects.so\");\n"
       "        field           U;\n        writeControl    none;\n        log             false;\n    }\n";
  for (const char* patch : kFlowPatches) {
    o << "    massFlux_" << patch << "\n    {\n"
      << common << "        name            " << patch
      << ";\n        operation       sum;\n        fields          (phi);\n    }\n";
    o << "    enthalpyFlux_" << patch << "\n    {\n"
      << common << "        name            " << patch
      << ";\n        operation       weightedSum;\n        weightField     phi;\n"
         "        fields          (T magSqr(U));\n    }\n";
  }
  o << "    wallSurface\n    {\n        type            surfaces;\n        libs            (\"libsampling.so\");\n"
       "        writeControl    writeTime;\n        surfaceFormat   vtk;\n        formatOptions\n        {\n"
       "            vtk\n            {\n                format  ascii;\n                legacy  true;\n"
       "            }\n        }\n        interpolationScheme cell;\n        fields          (T);\n"
       "        surfaces\n        (\n            testSurface\n            {\n                type        patch;\n"
       "                patches     (testSurface);\n                interpolate false;\n            }\n"
       "        );\n    }\n}\n";
  return o.str();
}

std::string fvSchemes() {
  return header("dictionary", "fvSchemes", "system") +
         "ddtSchemes\n{\n    default         steadyState;\n}\n\n"
         "gradSchemes\n{\n    default         Gauss linear;\n    grad(U)         cellLimited Gauss linear 1;\n"
         "    grad(h)         cellLimited Gauss linear 1;\n}\n\n"
         "divSchemes\n{\n    default         none;\n"
         "    div(phi,U)      bounded Gauss linearUpwind grad(U);\n"
         "    div(phi,h)      bounded Gauss linearUpwind grad(h);\n"
         "    div(phi,K)      bounded Gauss linear;\n"
         "    div(phi,k)      bounded Gauss upwind;\n"
         "    div(phi,omega)  bounded Gauss upwind;\n"
         "    div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear;\n}\n\n"
         "laplacianSchemes\n{\n    default         Gauss linear limited corrected 0.33;\n}\n\n"
         "interpolationSchemes\n{\n    default         linear;\n}\n\n"
         "snGradSchemes\n{\n    default         limited corrected 0.33;\n}\n\n"
         "wallDist\n{\n    method          meshWave;\n}\n";
}

// One dictionary entry at the depth of a boundary or sub-dictionary entry, its value in column 25.
std::string line(const std::string& key, const std::string& value) {
  std::string k = key;
  k.resize(std::max<size_t>(16, key.size() + 1), ' ');
  return "        " + k + value + ";\n";
}

// The pressure-velocity coupling. SIMPLEC (`consistent yes`, no field relaxation, 0.9 on the equations, T
// bounded by fvOptions in the start) converges from the setFields start where SIMPLE circles, in 1.5-1.7x
// fewer iterations (docs/FLOW.md, "SIMPLEC"); 0.7 on h converged as slowly as SIMPLE, and 0.7 on all the
// equations swung the square's eta between 0.09 and 0.13 without settling. SIMPLE keeps the relaxation it
// had (p 0.3, rho 0.1, 0.7): the earlier cases' numbers. Both bound the pressure while the jet and the
// channel settle.
std::string fvSolution(bool simplec) {
  struct Coupling {
    const char *consistent, *p, *rho, *equations;
  };
  const Coupling c = simplec ? Coupling{"yes", "1", "1", "0.9"} : Coupling{"no", "0.3", "0.1", "0.7"};
  return header("dictionary", "fvSolution", "system") +
         "solvers\n{\n    p\n    {\n        solver          GAMG;\n        smoother        GaussSeidel;\n"
         "        tolerance       1e-8;\n        relTol          0.05;\n    }\n\n"
         "    \"(U|h|k|omega)\"\n    {\n        solver          smoothSolver;\n        smoother        "
         "symGaussSeidel;\n"
         "        tolerance       1e-9;\n        relTol          0.1;\n    }\n}\n\n"
         "SIMPLE\n{\n    nNonOrthogonalCorrectors 0;\n    consistent      " +
         c.consistent +
         ";\n    transonic       no;\n"
         "    pMinFactor      0.8;\n    pMaxFactor      1.2;\n}\n\n"
         "relaxationFactors\n{\n    fields\n    {\n" +
         line("p", c.p) + line("rho", c.rho) + "    }\n    equations\n    {\n" + line("U", c.equations) +
         line("h", c.equations) + line("\"(k|omega)\"", c.equations) + "    }\n}\n";
}

std::string decomposeParDict(int np) {
  return header("dictionary", "decomposeParDict", "system") + "numberOfSubdomains " + std::to_string(np) +
         ";\n\nmethod          hierarchical;\n\nhierarchicalCoeffs\n{\n    n               (" + std::to_string(np) +
         " 1 1);\n    order           xyz;\n}\n";
}

// SIMPLEC's first iterations, before the jet and the channel have settled, can drive the temperature
// negative where the plenum's pressure step meets the hot gas (the tiny preset stopped with a floating-point
// exception in the thermophysics at iteration 2). limitTemperature clips T to bounds no subsonic adiabatic
// solution reaches: the static temperature lies between 0.83 of the coldest total temperature (Mach 1) and
// the hottest one, so half the one and 1.5 times the other only ever act in that start.
std::string fvOptions(const FilmCoolingConditions& c) {
  return header("dictionary", "fvOptions", "constant") +
         "limitT\n{\n    type            limitTemperature;\n    active          yes;\n"
         "    selectionMode   all;\n    min             " +
         num(0.5 * std::min(c.plenumTotalTemperature, c.crossflowTotalTemperature)) + ";\n    max             " +
         num(1.5 * std::max(c.plenumTotalTemperature, c.crossflowTotalTemperature)) + ";\n}\n";
}

std::string thermophysicalProperties() {
  return header("dictionary", "thermophysicalProperties", "constant") +
         "thermoType\n{\n    type            heRhoThermo;\n    mixture         pureMixture;\n"
         "    transport       sutherland;\n    thermo          hConst;\n    equationOfState perfectGas;\n"
         "    specie          specie;\n    energy          sensibleEnthalpy;\n}\n\n"
         "mixture\n{\n    specie\n    {\n        molWeight       " +
         num(8314.47 / kGasConstantAir) + ";\n    }\n    thermodynamics\n    {\n        Cp              " +
         num(kCpAir) +
         ";\n        Hf              0;\n    }\n    transport\n    {\n        As              1.458e-06;\n"
         "        Ts              110.4;\n    }\n}\n";
}

// One field file with its boundary conditions: `entries` maps a patch name or regex to its entry body.
std::string field(const std::string& cls, const std::string& name, const std::string& dims, const std::string& internal,
                  const std::vector<std::pair<std::string, std::string>>& entries) {
  std::string s = header(cls, name, "0") + "dimensions      " + dims + ";\n\ninternalField   " + internal +
                  ";\n\nboundaryField\n{\n";
  for (const auto& [patch, body] : entries) s += "    " + patch + "\n    {\n" + body + "    }\n";
  return s + "}\n";
}

void writeFields(const fs::path& d, const FilmCoolingOptions& opt, const FilmCoolingPlan& p) {
  const FilmCoolingConditions& c = opt.conditions;
  const std::string sym = line("type", "symmetry");
  const std::string zeroGrad = line("type", "zeroGradient");
  auto uniform = [](double v) { return "uniform " + num(v); };
  auto fixed = [&](double v) { return line("type", "fixedValue") + line("value", uniform(v)); };
  auto inletOutlet = [&](double v) {
    return line("type", "inletOutlet") + line("inletValue", uniform(v)) + line("value", uniform(v));
  };
  const std::string uInf = "(" + num(p.uInf) + " 0 0)";
  foam::writeText(d / "0.orig/U",
                  field("volVectorField", "U", "[0 1 -1 0 0 0 0]", "uniform (0 0 0)",
                        {{"\"(crossflowInlet|plenumInlet)\"",
                          line("type", "pressureInletOutletVelocity") + line("value", "uniform (0 0 0)")},
                         {"outlet", line("type", "inletOutlet") + line("inletValue", "uniform (0 0 0)") +
                                        line("value", "uniform " + uInf)},
                         {kSymmetry, sym},
                         {kWalls, line("type", "noSlip")}}));
  auto total = [&](const char* type, const char* key, double v) {
    return line("type", type) + line(key, uniform(v)) + line("gamma", num(kGammaAir)) + line("psi", "thermo:psi") +
           line("value", uniform(v));
  };
  foam::writeText(d / "0.orig/p", field("volScalarField", "p", "[1 -1 -2 0 0 0 0]", uniform(p.pInf),
                                        {{"crossflowInlet", total("totalPressure", "p0", c.crossflowTotalPressure)},
                                         {"plenumInlet", total("totalPressure", "p0", c.plenumTotalPressure)},
                                         {"outlet", fixed(p.pOutlet)},
                                         {kSymmetry, sym},
                                         {kWalls, zeroGrad}}));
  foam::writeText(d / "0.orig/T",
                  field("volScalarField", "T", "[0 0 0 1 0 0 0]", uniform(p.tInf),
                        {{"crossflowInlet", total("totalTemperature", "T0", c.crossflowTotalTemperature)},
                         {"plenumInlet", total("totalTemperature", "T0", c.plenumTotalTemperature)},
                         {"outlet", inletOutlet(p.tInf)},
                         {kSymmetry, sym},
                         {kWalls, zeroGrad}}));  // adiabatic: the wall takes the adiabatic wall temperature
  // Turbulence at each inlet: k from the intensity of its planned velocity, omega from nut / nu.
  auto kOf = [&](double u) { return 1.5 * (c.turbulenceIntensity * u) * (c.turbulenceIntensity * u); };
  const double kC = kOf(p.uInf), kP = kOf(p.plenumInletVelocity);
  const double nuC = p.muInf / p.rhoInf;
  const double rhoP = c.plenumTotalPressure / (kGasConstantAir * c.plenumTotalTemperature);
  const double nuP = sutherlandViscosity(c.plenumTotalTemperature) / rhoP;
  const double wC = kC / (nuC * c.viscosityRatio), wP = kP / (nuP * c.viscosityRatio);
  foam::writeText(d / "0.orig/k", field("volScalarField", "k", "[0 2 -2 0 0 0 0]", uniform(kC),
                                        {{"crossflowInlet", fixed(kC)},
                                         {"plenumInlet", fixed(kP)},
                                         {"outlet", inletOutlet(kC)},
                                         {kSymmetry, sym},
                                         {kWalls, line("type", "kqRWallFunction") + line("value", uniform(kC))}}));
  foam::writeText(d / "0.orig/omega",
                  field("volScalarField", "omega", "[0 0 -1 0 0 0 0]", uniform(wC),
                        {{"crossflowInlet", fixed(wC)},
                         {"plenumInlet", fixed(wP)},
                         {"outlet", inletOutlet(wC)},
                         {kSymmetry, sym},
                         {kWalls, line("type", "omegaWallFunction") + line("value", uniform(wC))}}));
  const std::string calc = line("type", "calculated") + line("value", "uniform 0");
  foam::writeText(d / "0.orig/nut",
                  field("volScalarField", "nut", "[0 2 -1 0 0 0 0]", "uniform 0",
                        {{"\"(crossflowInlet|plenumInlet|outlet)\"", calc},
                         {kSymmetry, sym},
                         {kWalls, line("type", "nutUSpaldingWallFunction") + line("value", "uniform 0")}}));
  foam::writeText(d / "0.orig/alphat", field("volScalarField", "alphat", "[1 -1 -1 0 0 0 0]", "uniform 0",
                                             {{"\"(crossflowInlet|plenumInlet|outlet)\"", calc},
                                              {kSymmetry, sym},
                                              {kWalls, line("type", "compressible::alphatWallFunction") +
                                                           line("Prt", "0.85") + line("value", "uniform 0")}}));
  // The channel starts at the mainstream's state, the plenum and the hole at rest at the plenum's totals:
  // from one uniform state the plenum inlet's pressure step drove the first iterations' velocity to
  // thousands of m/s.
  foam::writeText(d / "system/setFieldsDict",
                  header("dictionary", "setFieldsDict", "system") +
                      "defaultFieldValues\n(\n    volVectorFieldValue U (0 0 0)\n    volScalarFieldValue p " +
                      num(c.plenumTotalPressure) + "\n    volScalarFieldValue T " + num(c.plenumTotalTemperature) +
                      "\n);\n\nregions\n(\n    boxToCell\n    {\n        box " + vec({p.x0 - p.D, 0, -p.D}) + " " +
                      vec({p.x1 + p.D, p.height + p.D, p.halfPitch + p.D}) +
                      ";\n        fieldValues\n        (\n            volVectorFieldValue U " + uInf +
                      "\n            volScalarFieldValue p " + num(p.pInf) + "\n            volScalarFieldValue T " +
                      num(p.tInf) + "\n        );\n    }\n);\n");
}

}  // namespace

std::string filmCoolingControlDict(int endTime) { return controlDict(endTime); }

void writeFilmCoolingCase(const std::string& dir, const TriMesh& platePiece, const FilmCoolingOptions& opt,
                          const FilmCoolingPlan& p) {
  const fs::path d(dir);
  std::error_code ec;
  for (const char* sub : {"system", "constant/triSurface", "0.orig"}) fs::create_directories(d / sub, ec);
  if (ec) throw Error(dir, "cannot create the case folder: " + ec.message());
  writeStl((d / "constant/triSurface/plate.stl").string(), platePiece);
  foam::writeText(d / "system/blockMeshDict", blockMeshDict(p));
  foam::writeText(d / "system/surfaceFeatureExtractDict", surfaceFeatureExtractDict());
  foam::writeText(d / "system/snappyHexMeshDict", snappyHexMeshDict(opt, p));
  foam::writeText(d / "system/topoSetDict", topoSetDict(p));
  foam::writeText(d / "system/createPatchDict", createPatchDict());
  foam::writeText(d / "system/controlDict", controlDict(opt.iterations));
  foam::writeText(d / "system/fvSchemes", fvSchemes());
  foam::writeText(d / "system/fvSolution", fvSolution(opt.simplec));
  foam::writeText(d / "system/decomposeParDict", decomposeParDict(opt.np));
  foam::writeText(d / "constant/thermophysicalProperties", thermophysicalProperties());
  if (opt.simplec) foam::writeText(d / "constant/fvOptions", fvOptions(opt.conditions));
  foam::writeText(d / "constant/turbulenceProperties",
                  header("dictionary", "turbulenceProperties", "constant") +
                      "simulationType  RAS;\n\nRAS\n{\n    RASModel        kOmegaSST;\n    turbulence      on;\n"
                      "    printCoeffs     on;\n}\n");
  writeFields(d, opt, p);
  foam::writeScript(d / "Allrun",
                    foam::allrunScript("film-cooling case", "postProcessing/wallTemperature/*/surfaceFieldValue.dat",
                                       {"blockMesh", "surfaceFeatureExtract", "snappyHexMesh -overwrite", "topoSet",
                                        "createPatch -overwrite", "checkMesh"},
                                       {"setFields"}, "rhoSimpleFoam"));
  foam::writeScript(d / "Allclean", foam::allcleanScript("constant/triSurface/plate.eMesh"));
  foam::writeText(d / "case.foam", "");  // ParaView opens the case through this file

  nlohmann::json j;
  const FilmCoolingGeometry& g = opt.geometry;
  j["geometry"] = {{"diameter", g.diameter},         {"inclination_deg", g.inclinationDeg},
                   {"length_over_d", g.lengthOverD}, {"pitch_over_d", g.pitchOverD},
                   {"plate_thickness", p.t},         {"x_trailing_edge", p.xTrailing},
                   {"column", {p.colA, p.colB}},     {"test_surface_x", {p.xTrailing, p.xTestEnd}},
                   {"channel_x", {p.x0, p.x1}},      {"channel_height", p.height},
                   {"half_pitch", p.halfPitch},      {"plenum_depth", p.plenumDepth}};
  const FilmCoolingConditions& c = opt.conditions;
  j["conditions"] = {{"crossflow_total_temperature", c.crossflowTotalTemperature},
                     {"crossflow_total_pressure", c.crossflowTotalPressure},
                     {"plenum_total_temperature", c.plenumTotalTemperature},
                     {"plenum_total_pressure", c.plenumTotalPressure},
                     {"reynolds", c.reynolds},
                     {"turbulence_intensity", c.turbulenceIntensity},
                     {"viscosity_ratio", c.viscosityRatio}};
  j["mainstream"] = {{"mach", p.machInf},
                     {"velocity", p.uInf},
                     {"static_temperature", p.tInf},
                     {"static_pressure", p.pInf},
                     {"outlet_static_pressure", p.pOutlet},
                     {"coolant_flow_planned", p.coolantFlowPlanned},
                     {"density", p.rhoInf},
                     {"viscosity", p.muInf}};
  j["ideal_jet"] = {{"velocity", p.uJetIdeal}, {"density", p.rhoJetIdeal}, {"half_hole_mass_flow", p.massFlowIdeal}};
  const FilmCoolingMesh& m = opt.mesh;
  j["mesh"] = {{"cells_per_d", m.cellsPerD},
               {"channel_cells_y", m.channelCellsY},
               {"wall_grading", m.wallGrading},
               {"surface_level", m.surfaceLevel},
               {"feature_level", std::max(m.surfaceLevel, m.featureLevel)},
               {"jet_level", m.jetLevel},
               {"near_level", m.nearLevel},
               {"lateral_splits", m.lateralSplits},
               {"lateral_length", m.lateralLength},
               {"lateral_height", m.lateralHeight},
               {"lateral_width", m.lateralWidth},
               {"hole_layers", m.holeLayers},
               {"background_cells_x", {p.cellsX[0], p.cellsX[1], p.cellsX[2], p.cellsX[3]}},
               {"background_cells_z", p.cellsZ}};
  j["solver"] = {{"iterations", opt.iterations},
                 {"average_window", opt.averageWindow},
                 {"tolerance", opt.tolerance},
                 {"simplec", opt.simplec},
                 {"np", opt.np}};
  foam::writeText(d / "levelmorph_case.json", j.dump(2) + "\n");
}

}  // namespace lm
