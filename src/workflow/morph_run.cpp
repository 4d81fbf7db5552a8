#include "levelmorph/morph_run.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>

#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/reinitialise.h"
#include "levelmorph/shape_hash.h"
#include "levelmorph/vdb_io.h"
#include "levelmorph/vtk_io.h"

namespace lm {

namespace fs = std::filesystem;

namespace {

// The caller's OpenMP team size, changed for the length of one morphToFolder call and put back on every
// way out. omp_set_num_threads sets the calling thread's count for the parallel regions it starts later
// (the morph's loops), so without the restore a run would leave its caller one thread short.
class ThreadCountScope {
 public:
  ThreadCountScope() : saved_(omp_get_max_threads()) {}
  ~ThreadCountScope() { omp_set_num_threads(saved_); }
  ThreadCountScope(const ThreadCountScope&) = delete;
  ThreadCountScope& operator=(const ThreadCountScope&) = delete;
  int saved() const { return saved_; }
  void set(int n) { omp_set_num_threads(n); }
  void restore() { omp_set_num_threads(saved_); }

 private:
  int saved_;
};

const char* engineName(MorphEngine e) { return e == MorphEngine::Arrival ? "arrival" : "pde"; }

nlohmann::json summary(const MorphResult& r, const MorphOptions& opt, const MorphOutput& out) {
  nlohmann::json j;
  j["source"] = out.sourceName;
  j["target"] = out.targetName;
  j["engine"] = engineName(opt.engine);
  j["spacing"] = opt.spacing == FrameSpacing::Time ? "time" : "volume";
  j["voxel_size"] = r.voxelSize;
  j["tolerance_voxels"] = opt.tolerance;
  j["converged"] = r.converged;
  j["final_time"] = r.finalTime;
  j["steps"] = r.steps;
  if (!r.note.empty()) j["note"] = r.note;
  j["frames"] = nlohmann::json::array();
  for (const FrameRecord& f : r.frames)
    j["frames"].push_back({{"index", f.index},
                           {"time", f.time},
                           {"volume", f.volume},
                           {"area", f.area},
                           {"genus", f.genus},
                           {"watertight", f.watertight},
                           {"similarity_M", f.similarity},
                           {"symmetric_difference", f.symmetricDifference},
                           {"max_distance_to_target_voxels", f.maxDistanceVoxels},
                           {"stl", out.stl ? "frames/" + MorphOutput::frameName(f.index, "stl") : ""}});
  return j;
}

void writeText(const std::string& path, const std::string& text) {
  writeStreamAtomically(path, [&](std::ostream& o) { o << text; });
}

std::string csv(const MorphResult& r) {
  std::string s = "index,time,volume,area,genus,watertight,similarity_M,symmetric_difference,max_distance_voxels\n";
  char line[256];
  for (const FrameRecord& f : r.frames) {
    std::snprintf(line, sizeof line, "%d,%.9g,%.9g,%.9g,%lld,%d,%.9g,%.9g,%.6g\n", f.index, f.time, f.volume, f.area,
                  (long long)f.genus, int(f.watertight), f.similarity, f.symmetricDifference, f.maxDistanceVoxels);
    s += line;
  }
  return s;
}

std::string pvd(const MorphResult& r) {
  std::string s =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  "
      "<Collection>\n";
  char line[160];
  for (const FrameRecord& f : r.frames) {
    std::snprintf(line, sizeof line, "    <DataSet timestep=\"%d\" part=\"0\" file=\"frames/%s\"/>\n", f.index,
                  MorphOutput::frameName(f.index, "vtp").c_str());
    s += line;
  }
  return s + "  </Collection>\n</VTKFile>\n";
}

// Written first into every folder morphToFolder builds: a folder that has it is levelmorph's own output,
// which a later run may replace; anything else at the output path is the user's and is never deleted.
constexpr const char* kMarkerName = ".levelmorph-morph";

// The files the solids were read from (Mesh leaves are named by their path when loaded from a file).
// Iterative, and only through subtrees holding a mesh leaf: a solid's tree may be 100k nodes deep.
void collectInputFiles(const Solid& root, std::vector<fs::path>& out) {
  std::vector<const Solid*> todo{&root};
  while (!todo.empty()) {
    const Solid::Node& n = todo.back()->node();
    todo.pop_back();
    std::error_code ec;
    if (n.kind == SolidKind::Mesh && fs::is_regular_file(n.name, ec)) out.push_back(fs::canonical(n.name, ec));
    for (const Solid& c : n.children)
      if (!c.analytic()) todo.push_back(&c);
  }
}

bool isInside(const fs::path& file, const fs::path& dir) {
  return std::mismatch(dir.begin(), dir.end(), file.begin(), file.end()).first == dir.end();
}

// Throws unless `p` is absent, an empty folder, or a morph output folder that holds none of the inputs:
// the one rule for what the output folder and its .partial / .old companions may replace.
void checkReplaceable(const fs::path& p, const std::vector<fs::path>& inputs) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(p, ec))) return;
  if (fs::is_directory(fs::symlink_status(p, ec)) && fs::is_empty(p, ec) && !ec) return;  // nothing to lose
  if (!isMorphOutputFolder(p.string()))
    throw Error(p.string(), std::string("exists and is not a levelmorph morph output (it has no ") + kMarkerName +
                                "); move it away or choose another output folder");
  const fs::path real = fs::canonical(p, ec);
  for (const fs::path& in : inputs)
    if (!ec && isInside(in, real))
      throw Error(p.string(), "holds the input '" + in.string() + "'; choose another output folder");
}

// Moves the finished folder into place, replacing an older result only now (and only a morph output).
void publish(const fs::path& partial, const fs::path& dir, const std::vector<fs::path>& inputs) {
  std::error_code ec;
  const fs::path old = dir.string() + ".old";
  checkReplaceable(dir, inputs);
  checkReplaceable(old, inputs);
  fs::remove_all(old, ec);
  if (fs::exists(fs::symlink_status(dir, ec))) {
    fs::rename(dir, old, ec);
    if (ec) throw Error(dir.string(), "cannot replace the existing output folder: " + ec.message());
  }
  fs::rename(partial, dir, ec);
  if (ec) throw Error(dir.string(), "cannot move the finished output into place: " + ec.message());
  fs::remove_all(old, ec);
}

}  // namespace

std::string MorphOutput::frameName(int index, std::string_view ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%03d.", index);
  return buf + std::string(ext);
}

std::string MorphOutput::framePath(int index, std::string_view ext) const {
  return (fs::path(dir) / "frames" / frameName(index, ext)).string();
}

std::string MorphOutput::summaryPath() const { return (fs::path(dir) / "summary.json").string(); }

MorphResult readMorphSummary(const std::string& dir) {
  const std::string path = MorphOutput{.dir = dir}.summaryPath();
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (!j.is_object() || !j.contains("frames") || !j["frames"].is_array()) throw Error(path, "unreadable morph summary");
  try {
    MorphResult r;
    r.converged = j.value("converged", false);
    r.finalTime = j.value("final_time", 0.0);
    r.steps = j.value("steps", 0);
    r.voxelSize = j.value("voxel_size", 0.0);
    r.note = j.value("note", "");
    for (const auto& f : j["frames"]) {
      FrameRecord rec;
      rec.index = f.at("index").get<int>();
      rec.time = f.at("time").get<double>();
      rec.volume = f.value("volume", 0.0);
      rec.area = f.value("area", 0.0);
      rec.genus = f.value("genus", int64_t(0));
      rec.watertight = f.value("watertight", false);
      rec.similarity = f.value("similarity_M", 0.0);
      rec.symmetricDifference = f.value("symmetric_difference", 0.0);
      rec.maxDistanceVoxels = f.value("max_distance_to_target_voxels", 0.0);
      r.frames.push_back(rec);
    }
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, std::string("unreadable morph summary: ") + e.what());
  }
}

bool isMorphOutputFolder(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec) && fs::is_regular_file(fs::path(path) / kMarkerName, ec);
}

MorphResult morphToFolder(const Solid& a, const Solid& b, const MorphOptions& opt, const MorphOutput& out,
                          const ProgressFn& progress, std::vector<FrameShape>* shapes) {
  if (out.dir.empty()) throw Error("output.dir", "no output folder given");
  const fs::path dir(out.dir), partial = out.dir + ".partial";
  // Checked before the work, so that a folder that cannot be replaced costs nothing, and again at publish.
  std::vector<fs::path> inputs;
  for (const Solid* s : {&a, &b}) collectInputFiles(*s, inputs);
  if (opt.region) collectInputFiles(*opt.region, inputs);
  for (const char* suffix : {"", ".partial", ".old"}) checkReplaceable(out.dir + suffix, inputs);
  std::error_code ec;
  fs::remove_all(partial, ec);
  fs::create_directories(partial / "frames", ec);
  if (ec) throw Error(out.dir, "cannot create the output folder: " + ec.message());
  // While the worker below runs, the frames are cut with one OpenMP thread fewer, so that the two never
  // compete for a core (a descheduled thread stalls every barrier of the team).
  ThreadCountScope team;
  if (shapes) shapes->clear();
  try {
    writeText((partial / kMarkerName).string(), "{\"written_by\": \"levelmorph morph\", \"version\": 1}\n");
    // Each frame's surface is analysed and written by a worker while the next frame is cut (one frame
    // in flight, and one mesh); its statistics join the record once it is done. The
    // worker hands its mesh back, and the next extraction and analysis reuse that storage and the
    // analysis buffers: fresh arrays for every frame cost more in page faults than the work in them.
    struct Done {
      int index;
      MeshStats stats;
      TriMesh mesh;
      FrameShape shape;  // when the caller keeps them
    };
    std::vector<std::pair<int, MeshStats>> stats;
    // Declared before the future: a running worker's future waits for it when destroyed.
    AnalyseBuffers buffers;  // one worker at a time uses them
    TriMesh spare;
    std::future<Done> pending;
    auto collect = [&] {
      if (pending.valid()) {
        Done d = pending.get();  // rethrows a failed write
        stats.emplace_back(d.index, d.stats);
        spare = std::move(d.mesh);
        if (shapes) shapes->push_back(std::move(d.shape));
      }
      team.restore();
    };
    MorphResult res = morph(
        a, b, opt,
        [&](const SdfGrid& frame, FrameRecord& rec) {
          // The previous frame's worker overlaps the cut of this frame, and its extraction too where the
          // frame is small; a large one waits for it, so that one mesh is held at a time (at N = 2000 a
          // frame's mesh and its analysis take about 2 GB).
          constexpr size_t kLargeFrame = size_t(64) << 10;  // leaves: 128 MB
          if (frame.leafCount() > kLargeFrame ||
              (pending.valid() && pending.wait_for(std::chrono::seconds(0)) == std::future_status::ready))
            collect();
          TriMesh m = std::move(spare);
          extractSurface(frame, m);
          const fs::path f = partial / "frames";
          if (out.vdb) {
            SdfGrid g = frame;
            reinitialise(g);
            writeVdb((f / MorphOutput::frameName(rec.index, "vdb")).string(), g);
          }
          collect();
          pending = std::async(std::launch::async, [&out, &buffers, f, keep = shapes != nullptr, index = rec.index,
                                                    m = std::move(m)]() mutable {
            const MeshStats s = analyse(m, buffers);
            if (out.stl) writeStl((f / MorphOutput::frameName(index, "stl")).string(), m);
            if (out.vtp) writeVtp((f / MorphOutput::frameName(index, "vtp")).string(), m);
            FrameShape shape;
            if (keep) {
              shape.index = index;
              shape.mesh = stlRoundTrip(m);
              shape.hash = shapeHash(shape.mesh);
              if (!out.keepMeshes) shape.mesh = {};
            }
            return Done{index, s, std::move(m), std::move(shape)};
          });
          team.set(std::max(1, team.saved() - 1));
        },
        progress);
    collect();
    for (const auto& [index, s] : stats)
      for (FrameRecord& rec : res.frames)
        if (rec.index == index) {
          rec.volume = s.volume;
          rec.area = s.area;
          rec.genus = s.genus;
          rec.watertight = s.watertight();
        }
    writeText((partial / "summary.json").string(), summary(res, opt, out).dump(2) + "\n");
    writeText((partial / "summary.csv").string(), csv(res));
    // Stage times apart from the summary, which stays identical from run to run.
    nlohmann::json timing = nlohmann::json::object();
    for (const auto& [stage, sec] : res.seconds) timing[stage] = sec;
    writeText((partial / "timing.json").string(), timing.dump(2) + "\n");
    if (out.vtp) writeText((partial / "morph.pvd").string(), pvd(res));
    publish(partial, dir, inputs);
    return res;
  } catch (...) {
    fs::remove_all(partial, ec);
    throw;
  }
}

}  // namespace lm
