#include "test_support.h"

#include <gtest/gtest.h>
#include <sys/mount.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <numbers>
#include <random>
#include <vector>

namespace lm::test {

namespace fs = std::filesystem;

namespace {

// The folders tempDir made in this process, removed when it exits if every test passed: a failed test's
// folders stay for a look (so do all with LM_KEEP_TEST_DIRS set, e.g. to read a slow test's OpenFOAM
// cases). Before, every run left them all: 46 GB of /tmp/lm_* on the development machine.
class MadeFolders {
 public:
  void add(const fs::path& p) {
    std::lock_guard<std::mutex> lock(mutex_);
    paths_.push_back(p);
  }
  ~MadeFolders() {
    if (std::getenv("LM_KEEP_TEST_DIRS")) return;
    const ::testing::UnitTest* run = ::testing::UnitTest::GetInstance();
    if (!run || !run->Passed()) return;
    std::error_code ec;
    for (const fs::path& p : paths_) fs::remove_all(p, ec);
  }

 private:
  std::mutex mutex_;
  std::vector<fs::path> paths_;
};

MadeFolders& madeFolders() {
  // gtest's UnitTest is constructed first, so it is destroyed after `made`, whose destructor asks it.
  (void)::testing::UnitTest::GetInstance();
  static MadeFolders made;
  return made;
}

}  // namespace

std::string tempDir(const std::string& tag) {
  static std::random_device rd;
  fs::path p = fs::temp_directory_path() / ("lm_" + tag + "_" + std::to_string(rd()));
  fs::remove_all(p);
  fs::create_directories(p);
  madeFolders().add(p);
  return p.string();
}

TriMesh uvSphere(double r, const Vec3& c, int triangles) {
  // 2 * nu * (nv - 1) triangles for nu longitudes and nv latitude bands; pick nv = nu / 2.
  int nu = std::max(4, int(std::ceil(std::sqrt(triangles))));
  int nv = std::max(2, nu / 2);
  TriMesh m;
  m.vertices.push_back(c + Vec3{0, 0, r});
  for (int v = 1; v < nv; ++v) {
    double th = std::numbers::pi * v / nv;
    for (int u = 0; u < nu; ++u) {
      double ph = 2 * std::numbers::pi * u / nu;
      m.vertices.push_back(c +
                           Vec3{r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r * std::cos(th)});
    }
  }
  m.vertices.push_back(c + Vec3{0, 0, -r});
  auto ring = [&](int v, int u) { return 1 + (v - 1) * nu + (u % nu); };
  int south = int(m.vertices.size()) - 1;
  for (int u = 0; u < nu; ++u) m.triangles.push_back({0, ring(1, u), ring(1, u + 1)});
  for (int v = 1; v < nv - 1; ++v)
    for (int u = 0; u < nu; ++u) {
      m.triangles.push_back({ring(v, u), ring(v + 1, u), ring(v + 1, u + 1)});
      m.triangles.push_back({ring(v, u), ring(v + 1, u + 1), ring(v, u + 1)});
    }
  for (int u = 0; u < nu; ++u) m.triangles.push_back({south, ring(nv - 1, u + 1), ring(nv - 1, u)});
  return m;
}

TriMesh boxMesh(const Vec3& lo, const Vec3& hi) {
  TriMesh m;
  for (int n = 0; n < 8; ++n) m.vertices.push_back({n & 1 ? hi.x : lo.x, n & 2 ? hi.y : lo.y, n & 4 ? hi.z : lo.z});
  // Faces as quads (CCW from outside), split into two triangles.
  const int q[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (auto& f : q) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

int runCli(const std::string& args, std::string* output) {
  std::string cmd = std::string(LM_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  int status = pclose(p);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

SmallFilesystem::SmallFilesystem(size_t bytes) {
  const std::string dir = tempDir("smallfs");
  const std::string options = "size=" + std::to_string(bytes);
  if (::mount("tmpfs", dir.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, options.c_str()) == 0) path_ = dir;
}

SmallFilesystem::~SmallFilesystem() {
  if (!path_.empty()) ::umount2(path_.c_str(), MNT_DETACH);
}

}  // namespace lm::test

namespace lm::test {

SdfGrid analyticGrid(const std::function<double(const Vec3&)>& f, const BBox& box, double h, float bandwidth,
                     double lipschitz) {
  SdfGrid g = SdfGrid::covering(box, h, bandwidth);
  const double reach = (bandwidth + 0.5 * (kBlockDim - 1) * std::sqrt(3.0)) * h * lipschitz;
  std::vector<int64_t> leaves;
  for (int64_t l = 0; l < int64_t(g.blockCount()); ++l) {
    const Coord b = g.blockCoord(l);
    const double d = f(g.worldOf(Vec3{b.i * 8 + 3.5, b.j * 8 + 3.5, b.k * 8 + 3.5}));
    if (std::fabs(d) <= reach) {
      leaves.push_back(l);
    } else {
      g.setTile(b, d < 0);
    }
  }
  g.setLeaves(leaves);
  for (size_t s = 0; s < g.leafCount(); ++s) {
    const Coord b = g.leafBlock(int32_t(s));
    for (int z = 0; z < 8; ++z)
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
          const double d = f(g.worldOf(Coord{b.i * 8 + x, b.j * 8 + y, b.k * 8 + z}));
          g.leaf(int32_t(s)).v[localIndex(x, y, z)] =
              float(std::clamp(d, -double(g.background()), double(g.background())));
        }
  }
  return g;
}

}  // namespace lm::test
