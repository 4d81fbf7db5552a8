// The morph folder's contract (include/levelmorph/morph_run.h): frame names, the summary's reader, the
// frames' surfaces and hashes in memory, and the caller's OpenMP thread count left as it was.
#include "levelmorph/morph_run.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <filesystem>

#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/shape_hash.h"
#include "test_support.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

MorphOptions smallMorph() {
  MorphOptions o;
  o.frames = 4;
  o.lattice.resolution = 24;
  return o;
}

TEST(MorphOutput, FrameNamesAndPaths) {
  EXPECT_EQ(MorphOutput::frameName(7), "frame_007.stl");
  EXPECT_EQ(MorphOutput::frameName(12, "vtp"), "frame_012.vtp");
  EXPECT_EQ(MorphOutput::frameName(1234, "vdb"), "frame_1234.vdb");
  const MorphOutput out{.dir = "run/m"};
  EXPECT_EQ(out.framePath(3), "run/m/frames/frame_003.stl");
  EXPECT_EQ(out.summaryPath(), "run/m/summary.json");
}

TEST(MorphToFolder, ShapesInMemoryAreTheFramesOnDisk) {
  MorphOutput out;
  out.dir = test::tempDir("morph_run_shapes") + "/m";
  out.vtp = false;
  std::vector<FrameShape> shapes;
  const int threads = omp_get_max_threads();
  const MorphResult r = morphToFolder(Solid::sphere(0.5), Solid::box({0.8, 0.8, 0.8}), smallMorph(), out, {}, &shapes);
  EXPECT_EQ(omp_get_max_threads(), threads) << "morphToFolder restores the caller's thread count";
  ASSERT_EQ(shapes.size(), r.frames.size());
  for (size_t i = 0; i < shapes.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(shapes[i].index, r.frames[i].index);
    const TriMesh file = readStl(out.framePath(r.frames[i].index));
    EXPECT_EQ(shapes[i].mesh.triangles, file.triangles);
    EXPECT_EQ(shapes[i].hash, shapeHash(file));
  }

  const MorphResult back = readMorphSummary(out.dir);
  EXPECT_EQ(back.converged, r.converged);
  EXPECT_EQ(back.finalTime, r.finalTime);
  EXPECT_EQ(back.steps, r.steps);
  EXPECT_EQ(back.voxelSize, r.voxelSize);
  ASSERT_EQ(back.frames.size(), r.frames.size());
  for (size_t i = 0; i < r.frames.size(); ++i) {
    EXPECT_EQ(back.frames[i].index, r.frames[i].index);
    EXPECT_EQ(back.frames[i].time, r.frames[i].time);  // the JSON round trip is exact
    EXPECT_EQ(back.frames[i].volume, r.frames[i].volume);
    EXPECT_EQ(back.frames[i].genus, r.frames[i].genus);
    EXPECT_EQ(back.frames[i].watertight, r.frames[i].watertight);
    EXPECT_EQ(back.frames[i].maxDistanceVoxels, r.frames[i].maxDistanceVoxels);
  }
}

TEST(MorphToFolder, HashesWithoutMeshes) {
  MorphOutput out;
  out.dir = test::tempDir("morph_run_hashes") + "/m";
  out.vtp = false;
  out.keepMeshes = false;
  std::vector<FrameShape> shapes;
  const MorphResult r = morphToFolder(Solid::sphere(0.5), Solid::box({0.8, 0.8, 0.8}), smallMorph(), out, {}, &shapes);
  ASSERT_EQ(shapes.size(), r.frames.size());
  for (const FrameShape& f : shapes) {
    EXPECT_TRUE(f.mesh.vertices.empty() && f.mesh.triangles.empty());
    EXPECT_EQ(f.hash, shapeHash(readStl(out.framePath(f.index))));
  }
}

// Stopped between two frames (a progress callback that throws, as a cancel button would): by then the
// frames are cut with one thread fewer while a worker writes, and the count must still come back.
TEST(MorphToFolder, ThreadCountRestoredWhenStopped) {
  const int threads = omp_get_max_threads();
  MorphOutput out;
  out.dir = test::tempDir("morph_run_stopped") + "/m";
  const ProgressFn stop = [](std::string_view, double f) {
    if (f > 0.7) throw Error("test", "stopped");
  };
  EXPECT_THROW(morphToFolder(Solid::sphere(0.5), Solid::box({0.8, 0.8, 0.8}), smallMorph(), out, stop), Error);
  EXPECT_EQ(omp_get_max_threads(), threads);
  EXPECT_FALSE(fs::exists(out.dir + ".partial"));
  EXPECT_FALSE(fs::exists(out.dir));
}

TEST(ReadMorphSummary, RefusesAFolderWithout) {
  const std::string dir = test::tempDir("morph_run_no_summary");
  try {
    readMorphSummary(dir);
    FAIL() << "no summary.json, no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.source(), dir + "/summary.json");
  }
}

}  // namespace
}  // namespace lm
