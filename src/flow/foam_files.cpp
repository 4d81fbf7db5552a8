// What every OpenFOAM case writer and runner of the flow layer shares (foam_files.h).
#include "foam_files.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>

#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "levelmorph/evaluation_json.h"

namespace lm::foam {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string vec(const Vec3& v) { return "(" + num(v.x) + " " + num(v.y) + " " + num(v.z) + ")"; }

std::string fmt(double v, const char* f) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string snappyQualityControls(double minVol, const std::string& relaxedExtra) {
  return "meshQualityControls\n{\n    maxNonOrtho 65;\n    maxBoundarySkewness 20;\n    maxInternalSkewness 4;\n"
         "    maxConcave 80;\n    minVol " +
         fmt(minVol, "%g") +
         ";\n    minTetQuality 1e-15;\n    minArea -1;\n    minTwist 0.02;\n"
         "    minDeterminant 0.001;\n    minFaceWeight 0.05;\n    minVolRatio 0.01;\n    minTriangleTwist -1;\n"
         "    nSmoothScale 4;\n    errorReduction 0.75;\n    relaxed\n    {\n        maxNonOrtho 75;\n" +
         relaxedExtra + "    }\n}\n\n";
}

std::string header(const std::string& cls, const std::string& object, const std::string& location) {
  std::string s =
      "/*--------------------------------*- C++ -*----------------------------------*\\\n"
      "  Written by levelmorph for OpenFOAM v1912 (Debian's package). Edit freely; rerun with ./Allrun.\n"
      "\\*---------------------------------------------------------------------------*/\n"
      "FoamFile\n{\n    version     2.0;\n    format      ascii;\n    class       " +
      cls + ";\n";
  if (!location.empty()) s += "    location    \"" + location + "\";\n";
  s += "    object      " + object + ";\n}\n\n";
  return s;
}

void writeText(const fs::path& path, const std::string& text) {
  writeStreamAtomically(path.string(), [&](std::ostream& o) { o << text; });
}

void writeScript(const fs::path& path, const std::string& text) {
  writeText(path, text);
  ::chmod(path.c_str(), 0755);
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool onPath(const std::string& exe) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':'))
    if (!dir.empty() && access((fs::path(dir) / exe).c_str(), X_OK) == 0) return true;
  return false;
}

std::string fatalMessage(const std::string& log) {
  std::istringstream in(log);
  std::string l, msg, last;
  bool in_fatal = false;
  int taken = 0;
  while (std::getline(in, l)) {
    if (l.find("FOAM FATAL") != std::string::npos) {
      in_fatal = true;
      msg.clear();
      taken = 0;
      continue;
    }
    const size_t a = l.find_first_not_of(" \t");
    if (a == std::string::npos) continue;
    last = l.substr(a);
    if (in_fatal && taken < 3) {
      if (l.find("From function") != std::string::npos) {
        in_fatal = false;
        continue;
      }
      msg += (msg.empty() ? "" : " ") + l.substr(a);
      ++taken;
    }
  }
  return msg.empty() ? last : msg;
}

void requireTools(std::vector<std::string> programs, int np, const std::string& foamDir) {
  if (np > 1) programs.insert(programs.end(), {"decomposePar", "reconstructPar", "mpirun"});
  for (const auto& n : programs)
    if (!onPath(n))
      throw Error("openfoam", n + " not found on PATH; run scripts/setup (installs Debian's openfoam and openmpi-bin)");
  if (!fs::exists(fs::path(foamDir) / "etc" / "controlDict"))
    throw Error("openfoam", foamDir + "/etc/controlDict not found; set foamDir to OpenFOAM's WM_PROJECT_DIR");
}

std::string allrunScript(const std::string& title, const std::string& historyGlob,
                         const std::vector<std::string>& meshSteps, const std::vector<std::string>& preSolve,
                         const std::string& solver) {
  std::string s = "#!/bin/sh\n# Reruns this " + title +
                  " with Debian's OpenFOAM v1912 (apt-get install openfoam openmpi-bin); written by levelmorph.\n"
                  "# ./Allrun             mesh and solve (ranks from system/decomposeParDict; 1 = serial)\n"
                  "# ./Allrun mesh        mesh only\n"
                  "# Logs: log.<application>. History: " +
                  historyGlob +
                  "\n"
                  "cd \"${0%/*}\" || exit 1\n"
                  "export WM_PROJECT_DIR=\"${WM_PROJECT_DIR:-/usr/share/openfoam}\"\n"
                  "run() {\n    app=$1\n    echo \"Running $*\"\n"
                  "    \"$@\" > \"log.$app\" 2>&1 || { echo \"$app failed (exit $?): see log.$app\" >&2; exit 1; }\n}\n"
                  "NP=$(sed -n 's/^numberOfSubdomains *\\([0-9]*\\);.*/\\1/p' system/decomposeParDict)\n"
                  "NP=${NP:-1}\nROOT=\"\"\n[ \"$(id -u)\" -eq 0 ] && ROOT=\"--allow-run-as-root\"\n\n"
                  "rm -rf constant/polyMesh processor* 0\n";
  for (const auto& step : meshSteps) s += "run " + step + "\n";
  s += "mkdir -p 0 && cp 0.orig/* 0/\n";
  for (const auto& step : preSolve) s += "run " + step + "\n";
  s += "[ \"$1\" = mesh ] && exit 0\n\nif [ \"$NP\" -gt 1 ]; then\n    run decomposePar -force\n"
       "    echo \"Running mpirun -np $NP " +
       solver + " -parallel\"\n    mpirun $ROOT --oversubscribe -np \"$NP\" " + solver + " -parallel > log." + solver +
       " 2>&1 \\\n        || { echo \"" + solver + " failed: see log." + solver +
       "\" >&2; exit 1; }\n    run reconstructPar -latestTime\nelse\n    run " + solver + "\nfi\ntail -n 1 " +
       historyGlob + "\n";
  return s;
}

namespace {
// What a run writes besides the time folders, processor* and the logs: removed by Allclean and before a
// rerun in place alike.
// placements/: the drag case's other placements of the flow mesh (runPlacedDragCase), cases of their own.
constexpr const char* kRunOutputFolders[] = {"constant/polyMesh", "constant/extendedFeatureEdgeMesh", "postProcessing",
                                             "placements"};
}  // namespace

std::string allcleanScript(const std::string& extra) {
  std::string s =
      "#!/bin/sh\n# Removes the mesh, results and logs; keeps the case set-up.\ncd \"${0%/*}\" || exit 1\nrm -rf";
  for (const char* d : kRunOutputFolders) s += std::string(" ") + d;
  return s + " " + extra + " processor* log.* [1-9]* 0\n";
}

void removePreviousRun(const fs::path& caseDir) {
  std::error_code ec;
  if (!fs::is_regular_file(caseDir / "levelmorph_case.json", ec)) return;
  for (const char* d : kRunOutputFolders) fs::remove_all(caseDir / d, ec);
  std::vector<fs::path> old;
  for (const auto& e : fs::directory_iterator(caseDir, ec)) {
    const std::string n = e.path().filename().string();
    const bool time = !std::isnan(folderTime(n));
    if (e.is_directory(ec) ? time || n.rfind("processor", 0) == 0 : n.rfind("log.", 0) == 0) old.push_back(e.path());
  }
  for (const fs::path& p : old) fs::remove_all(p, ec);
}

void writeEvaluationFile(const std::string& workDir, const Evaluation& ev) {
  std::error_code ec;
  if (!fs::is_directory(workDir, ec)) return;
  try {
    writeText(fs::path(workDir) / "evaluation.json", evaluationToJson(ev));
  } catch (const Error&) {
  }
}

double Pipeline::remaining() const {
  return timeoutSeconds - std::chrono::duration<double>(Clock::now() - start).count();
}

bool Pipeline::step(const std::string& logName, const std::vector<std::string>& argv, ProcessResult* out,
                    const std::function<void()>& watch) {
  const double left = remaining();
  if (left <= 0) {
    ev.reason =
        "timeout: the evaluation took longer than " + fmt(timeoutSeconds, "%.0f") + " s (before " + argv[0] + ")";
    return false;
  }
  const ProcessResult r = runProcess(argv, dir.string(), (dir / ("log." + logName)).string(), left, env, watch);
  if (out) *out = r;
  if (r.timedOut) {
    ev.reason = "timeout: " + logName + " was killed after the evaluation's limit of " + fmt(timeoutSeconds, "%.0f") +
                " s (see log." + logName + ")";
    return false;
  }
  if (r.exitCode == 0 && r.signal == 0) return true;
  const std::string log = readFile(dir / ("log." + logName));
  if (r.signal == SIGFPE || log.find("signal 8") != std::string::npos ||
      log.find("Floating point exception") != std::string::npos) {
    const SolverReport s = parseSolverLog(log);
    ev.reason = logName + " diverged: floating-point exception (signal 8) at iteration " +
                std::to_string(s.lastIteration) + " (see log." + logName + ")";
    return false;
  }
  ev.reason = logName + " failed (" +
              (r.signal ? "signal " + std::to_string(r.signal) : "exit " + std::to_string(r.exitCode)) +
              "): " + fatalMessage(log);
  return false;
}

bool Pipeline::checkMesh() {
  if (!step("checkMesh", {"checkMesh"})) return false;
  const CheckMeshReport check = parseCheckMesh(readFile(dir / "log.checkMesh"));
  ev.diagnostics["cells"] = double(check.cells);
  ev.diagnostics["max_non_orthogonality"] = check.maxNonOrtho;
  ev.diagnostics["max_skewness"] = check.maxSkewness;
  if (check.ok) return true;
  std::string what;
  for (const auto& e : check.errors) what += (what.empty() ? "" : "; ") + e;
  ev.reason =
      "mesh: checkMesh failed " + std::to_string(check.failedChecks) + " check(s)" + (what.empty() ? "" : ": " + what);
  return false;
}

void Pipeline::copyInitialFields() const {
  std::error_code ec;
  fs::create_directories(dir / "0", ec);
  for (const auto& e : fs::directory_iterator(dir / "0.orig", ec))
    fs::copy_file(e.path(), dir / "0" / e.path().filename(), fs::copy_options::overwrite_existing, ec);
}

int solutionWriteInterval(int endTime) {
  for (int k = 20; k >= 10; --k)
    if (endTime > k && endTime % k == 0) return k;
  return endTime;
}

std::string controlDictTimes(const std::string& application, int endTime, int writeInterval) {
  std::ostringstream o;
  o << "application     " << application << ";\nstartFrom       latestTime;\nstartTime       0;\n"
    << "stopAt          endTime;\nendTime         " << endTime << ";\ndeltaT          1;\n"
    << "writeControl    timeStep;\nwriteInterval   " << writeInterval << ";\npurgeWrite      "
    << (writeInterval < endTime ? 10 : 0) << ";\nwriteFormat     ascii;\nwritePrecision  8;\n"
    << "writeCompression off;\ntimeFormat      general;\ntimePrecision   6;\nrunTimeModifiable true;\n\n";
  return o.str();
}

bool Pipeline::keepSolutionAt(int keep) const {
  std::error_code ec;
  const std::string name = std::to_string(keep);
  std::vector<fs::path> cases{dir};
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_directory() && e.path().filename().string().rfind("processor", 0) == 0) cases.push_back(e.path());
  std::sort(cases.begin(), cases.end());  // dir first, then processor0, ...
  const fs::path witness = cases.size() > 1 ? cases[1] : cases[0];
  if (!fs::is_directory(witness / name, ec)) return false;
  auto prune = [&](const fs::path& folder, bool earlierToo) {
    std::vector<fs::path> gone;
    for (const auto& e : fs::directory_iterator(folder, ec)) {
      const double t = folderTime(e.path().filename().string());
      if (e.is_directory() && t > 0 && t != keep && (earlierToo || t > keep)) gone.push_back(e.path());
    }
    for (const fs::path& g : gone) fs::remove_all(g, ec);
  };
  for (const fs::path& c : cases) prune(c, true);
  for (const auto& e : fs::directory_iterator(dir / "postProcessing", ec))
    if (e.is_directory()) prune(e.path(), false);
  return true;
}

void Pipeline::keepSolutionFor(size_t convergedAt, int endTime) {
  const int k = solutionWriteInterval(endTime);
  const int keep = convergedAt > 0 ? int(convergedAt) / k * k : endTime;
  if (keep > 0 && keepSolutionAt(keep)) ev.diagnostics["solution_time"] = keep;
}

bool Pipeline::requestWriteNow() const {
  const fs::path cd = dir / "system/controlDict";
  std::string text = readFile(cd);
  const std::string from = "stopAt          endTime;", to = "stopAt          writeNow;";
  const size_t at = text.find(from);
  if (at == std::string::npos) return false;
  try {
    // OpenFOAM re-reads a file whose time stamp is more than fileModificationSkew (10 s in v1912's
    // etc/controlDict) past the one it read: the new file is stamped at least 11 s after the old one, or
    // a solver that converged within 10 s of the case being written would never see it.
    struct stat before {};
    const bool stamped = ::stat(cd.c_str(), &before) == 0;
    writeText(cd, text.replace(at, from.size(), to));
    if (stamped) {
      const time_t when = std::max(std::time(nullptr), before.st_mtime + 11);
      const struct timespec times[2] = {{when, 0}, {when, 0}};
      ::utimensat(AT_FDCWD, cd.c_str(), times, 0);
    }
    return true;
  } catch (const Error&) {
    return false;
  }
}

double folderTime(const std::string& name) {
  char* end = nullptr;
  const double t = std::strtod(name.c_str(), &end);
  return end == name.c_str() || *end != '\0' ? std::nan("") : t;
}

std::string latestSolution(const fs::path& caseDir) {
  std::error_code ec;
  double best = 0;
  std::string name;
  for (const auto& e : fs::directory_iterator(caseDir, ec)) {
    if (!e.is_directory()) continue;
    const std::string n = e.path().filename().string();
    const double t = folderTime(n);
    if (!(t > best) || !fs::exists(e.path() / "U", ec)) continue;
    best = t;
    name = n;
  }
  return name;
}

bool Pipeline::mapSolutionFrom(const std::string& source, const std::string& method) {
  std::error_code ec;
  const fs::path src = fs::absolute(source, ec);
  const std::string time = latestSolution(src);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> argv{"mapFields", src.string(), "-consistent", "-sourceTime", time};
  if (!method.empty()) argv.insert(argv.end(), {"-mapMethod", method});
  std::string why;
  bool mapped = false;
  if (time.empty()) {
    why = "it has no solution";
  } else if (!step("mapFields", argv)) {
    why = ev.reason;
    ev.reason.clear();
  } else {
    // mapFields writes every field of the source, also those this case does not start from (rhoSimpleFoam's
    // rho): created new, their cells the source does not cover hold whatever memory held (1e+179 seen, and
    // a floating-point exception in the first iteration). Only the fields 0.orig has are kept.
    for (const auto& e : fs::directory_iterator(dir / "0", ec))
      if (e.is_regular_file() && !fs::exists(dir / "0.orig" / e.path().filename(), ec)) fs::remove(e.path(), ec);
    mapped = true;
    ev.startedFrom = (src / time).string();
  }
  ev.diagnostics["seconds_map"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!mapped) {
    const std::string n = "started cold: the warm start from " + src.string() + " failed (" + why + ")";
    ev.note = ev.note.empty() ? n : ev.note + "; " + n;
  }
  return mapped;
}

std::vector<std::string> Pipeline::solverCommand(const std::string& solver, int np) {
  if (np <= 1) return {solver};
  std::vector<std::string> argv = {"mpirun"};
  if (geteuid() == 0) argv.push_back("--allow-run-as-root");
  argv.insert(argv.end(), {"--oversubscribe", "-np", std::to_string(np), "-x", "WM_PROJECT_DIR", solver, "-parallel"});
  return argv;
}

}  // namespace lm::foam
