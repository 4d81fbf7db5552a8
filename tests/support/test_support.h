// Shared helpers for the tests: temporary folders, reference meshes, running the CLI.
#pragma once
#include <string>

#include "levelmorph/trimesh.h"

namespace lm::test {

// A fresh empty folder under the system temp dir, removed at process exit when every test of the process
// passed and LM_KEEP_TEST_DIRS is not set.
std::string tempDir(const std::string& tag);
// A UV sphere of radius r centred at c with roughly `triangles` triangles (closed, outward).
TriMesh uvSphere(double r, const Vec3& c, int triangles);
// The 12-triangle axis-aligned box [lo, hi] (closed, outward).
TriMesh boxMesh(const Vec3& lo, const Vec3& hi);
// Runs the levelmorph CLI with `args`; returns the exit status, stdout+stderr in `output`.
int runCli(const std::string& args, std::string* output = nullptr);

// A tmpfs of `bytes` mounted on a fresh folder, unmounted when destroyed: a disk that fills up. path() is
// empty where this process may not mount (not root, or a container without CAP_SYS_ADMIN); tests then
// GTEST_SKIP. /dev/full covers the simple case everywhere.
class SmallFilesystem {
 public:
  explicit SmallFilesystem(size_t bytes);
  ~SmallFilesystem();
  SmallFilesystem(const SmallFilesystem&) = delete;
  SmallFilesystem& operator=(const SmallFilesystem&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace lm::test

#include <functional>

#include "levelmorph/sdf_grid.h"

namespace lm::test {

// A narrow-band grid filled from a function that is 1-Lipschitz (|f(p) - f(q)| <= |p - q|) or a
// positive multiple `lipschitz` of one: leaves where the band may reach, tiles by the sign elsewhere.
SdfGrid analyticGrid(const std::function<double(const Vec3&)>& f, const BBox& box, double h,
                     float bandwidth = kDefaultBandwidth, double lipschitz = 1.0);

}  // namespace lm::test
