// OpenVDB export/import: exact round trips of our own grids, OpenVDB's view of the files, and import of
// level sets OpenVDB made itself.
#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "levelmorph/error.h"
#include "levelmorph/vdb_io.h"
#include "test_support.h"

namespace lm {
namespace {

// A sphere on a small lattice with an odd origin: leaves where the band reaches (set with setLeaves,
// filled by direct leaf writes), Inside tiles in the core, Outside tiles elsewhere, plus one leaf of
// arbitrary in-band values so the round trip cannot get away with recomputing distances.
SdfGrid sphereGrid() {
  SdfGrid g({-1.3, 0.45, 2.05}, 0.1, {5, 5, 5}, 3.0f);
  const Vec3 c = g.worldOf(Vec3{20, 20, 20});
  const double r = 1.5, bg = g.background();
  auto dist = [&](const Vec3& p) { return length(p - c) - r; };
  std::vector<int64_t> leaves;
  for (int64_t b = 0; b < int64_t(g.blockCount()); ++b) {
    const Coord bc = g.blockCoord(b);
    const double d = dist(g.worldOf(Vec3{bc.i * 8 + 3.5, bc.j * 8 + 3.5, bc.k * 8 + 3.5}));
    const double halfDiagonal = 3.5 * std::sqrt(3.0) * g.voxelSize();
    if (std::fabs(d) <= bg + halfDiagonal || b == 0) {
      leaves.push_back(b);
    } else if (d < 0) {
      g.setTile(bc, true);
    }
  }
  g.setLeaves(leaves);
  for (int32_t s = 0; s < int32_t(g.leafCount()); ++s) {
    const Coord b = g.leafBlock(s);
    for (int z = 0; z < 8; ++z)
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
          const double d =
              s == 0 ? std::sin(x + 3 * y + 7 * z) * bg : dist(g.worldOf(Coord{b.i * 8 + x, b.j * 8 + y, b.k * 8 + z}));
          g.leaf(s).v[localIndex(x, y, z)] = float(std::clamp(d, -bg, bg));
        }
  }
  return g;
}

// Tolerance 0 throughout: the file stores the float32 samples themselves, so bits must match.
void expectSameGrid(const SdfGrid& a, const SdfGrid& b) {
  EXPECT_EQ(a.origin(), b.origin());
  EXPECT_EQ(a.voxelSize(), b.voxelSize());
  EXPECT_EQ(a.blockDims(), b.blockDims());
  EXPECT_EQ(a.bandwidth(), b.bandwidth());
  EXPECT_EQ(a.background(), b.background());
  EXPECT_EQ(a.leafCount(), b.leafCount());
  EXPECT_EQ(a.insideTileCount(), b.insideTileCount());
  const Coord d = a.voxelDims();
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i < d.i; ++i)
        ASSERT_EQ(std::bit_cast<uint32_t>(a.value({i, j, k})), std::bit_cast<uint32_t>(b.value({i, j, k})))
            << i << " " << j << " " << k;
}

TEST(Vdb, RoundTripIsExact) {
  const std::string dir = test::tempDir("vdb_rt");
  const SdfGrid g = sphereGrid();
  ASSERT_GT(g.insideTileCount(), 0u);
  writeVdb(dir + "/s.vdb", g);
  EXPECT_FALSE(std::filesystem::exists(dir + "/s.vdb.tmp"));
  const SdfGrid back = readVdb(dir + "/s.vdb");
  expectSameGrid(g, back);
  for (int64_t b = 0; b < int64_t(g.blockCount()); ++b) {
    if (g.slotLinear(b) == SdfGrid::kInsideTile) {
      EXPECT_EQ(back.slotLinear(b), SdfGrid::kInsideTile) << b;
    }
  }
}

TEST(Vdb, OpenVdbSeesALevelSet) {
  const std::string dir = test::tempDir("vdb_native");
  const SdfGrid g = sphereGrid();
  writeVdb(dir + "/s.vdb", g, "shape");
  openvdb::initialize();
  openvdb::io::File file(dir + "/s.vdb");
  file.open();
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("shape"));
  file.close();
  ASSERT_TRUE(grid);
  EXPECT_EQ(grid->getGridClass(), openvdb::GRID_LEVEL_SET);
  EXPECT_EQ(grid->voxelSize(), openvdb::Vec3d(0.1, 0.1, 0.1));
  EXPECT_EQ(grid->background(), g.background());
  EXPECT_EQ(grid->activeVoxelCount(), g.leafCount() * kBlockVoxels);
  // Index (0,0,0) sits at the grid origin (tolerance: one rounding of origin + 0 * h).
  const openvdb::Vec3d o = grid->indexToWorld(openvdb::Coord(0, 0, 0));
  EXPECT_NEAR(o.x(), g.origin().x, 1e-12);
  EXPECT_NEAR(o.y(), g.origin().y, 1e-12);
  EXPECT_NEAR(o.z(), g.origin().z, 1e-12);
  auto acc = grid->getConstAccessor();
  const Coord d = g.voxelDims();
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i < d.i; ++i) ASSERT_EQ(acc.getValue(openvdb::Coord(i, j, k)), g.value({i, j, k}));
  EXPECT_LT(acc.getValue(openvdb::Coord(20, 20, 20)), 0.0f) << "the centre is inside";
}

TEST(Vdb, ImportsOpenVdbSphere) {
  const std::string dir = test::tempDir("vdb_foreign");
  openvdb::initialize();
  auto sphere =
      openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(1.0f, openvdb::Vec3f(0.3f, -0.2f, 5.0f), 0.05f);
  sphere->setName("ball");
  openvdb::io::File(dir + "/ball.vdb").write({sphere});

  const SdfGrid g = readVdb(dir + "/ball.vdb", "ball");
  EXPECT_EQ(g.voxelSize(), double(0.05f));                // the file's own voxel size, unchanged
  EXPECT_FLOAT_EQ(g.background(), sphere->background());  // recomputed as bandwidth * h: within an ulp
  // Every active voxel of the source comes back exactly at the same world position.
  auto acc = sphere->getConstAccessor();
  const openvdb::Vec3d o = sphere->indexToWorld(openvdb::Coord(0));
  const Vec3 shift = (g.origin() - Vec3{o.x(), o.y(), o.z()}) / g.voxelSize();
  const Coord lo{int32_t(std::lround(shift.x)), int32_t(std::lround(shift.y)), int32_t(std::lround(shift.z))};
  size_t checked = 0;
  for (auto it = sphere->cbeginValueOn(); it; ++it, ++checked) {
    const openvdb::Coord c = it.getCoord();
    ASSERT_EQ(g.value(Coord{c.x(), c.y(), c.z()} - lo), *it) << c;
  }
  EXPECT_EQ(checked, sphere->activeVoxelCount());
  EXPECT_TRUE(g.inside(Coord{6, -4, 100} - lo)) << "index of the centre (0.3,-0.2,5)/0.05";
  EXPECT_GT(g.insideTileCount(), 0u);
  EXPECT_FALSE(g.inside(Coord{6, -4, 100 + 25} - lo));
}

TEST(Vdb, RejectsWhatItCannotRepresent) {
  const std::string dir = test::tempDir("vdb_bad");
  openvdb::initialize();
  auto expectError = [&](const std::string& path, const std::string& name, const std::string& fragment) {
    try {
      readVdb(path, name);
      ADD_FAILURE() << "no error for " << path;
    } catch (const Error& e) {
      EXPECT_EQ(e.source(), path);
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  };
  std::ofstream(dir + "/text.vdb") << "not a vdb file";
  expectError(dir + "/text.vdb", "", "cannot read OpenVDB file");

  auto fog = openvdb::FloatGrid::create(0.0f);
  fog->setGridClass(openvdb::GRID_FOG_VOLUME);
  fog->setName("density");
  fog->tree().setValue(openvdb::Coord(1, 2, 3), 1.0f);
  auto stretched = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(1.0f, openvdb::Vec3f(0), 0.1f);
  stretched->setName("stretched");
  stretched->transform().preScale(openvdb::Vec3d(1, 1, 2));
  auto vec = openvdb::Vec3SGrid::create();
  vec->setName("velocity");
  openvdb::io::File(dir + "/mixed.vdb").write({vec, fog, stretched});
  expectError(dir + "/mixed.vdb", "density", "fog volume");
  expectError(dir + "/mixed.vdb", "stretched", "axis-aligned cubes");
  expectError(dir + "/mixed.vdb", "velocity", "not a float level set");
  expectError(dir + "/mixed.vdb", "nothing", "no grid named 'nothing'");
  openvdb::io::File(dir + "/vec.vdb").write({vec});
  expectError(dir + "/vec.vdb", "", "no float grid");
}

// OpenVDB is opened on first use from the levelmorph_vdb module (src/io/vdb_loader/). With the module
// path pointing nowhere, a command that writes no .vdb still works (it never opens the module), and one
// that does fails with one line naming the path, leaving no file behind. Each runs the CLI in its own
// process, where the module is not loaded yet.
TEST(Vdb, ModuleIsOpenedOnlyForVdbAndItsAbsenceIsAClearError) {
  const std::string dir = test::tempDir("vdb_module");
  const std::string missing = dir + "/no_such_module.so";
  ASSERT_EQ(setenv("LEVELMORPH_VDB_MODULE", missing.c_str(), 1), 0);
  std::string vtp, vdb;
  const int rcVtp = test::runCli("voxelize sphere:r=0.4 --res 16 -q -o " + dir + "/s.vti", &vtp);
  const int rcVdb = test::runCli("voxelize sphere:r=0.4 --res 16 -q -o " + dir + "/s.vdb", &vdb);
  unsetenv("LEVELMORPH_VDB_MODULE");
  EXPECT_EQ(rcVtp, 0) << vtp;
  EXPECT_TRUE(std::filesystem::exists(dir + "/s.vti"));
  EXPECT_NE(rcVdb, 0);
  EXPECT_NE(vdb.find(missing), std::string::npos) << vdb;
  EXPECT_NE(vdb.find("LEVELMORPH_VDB_MODULE"), std::string::npos) << vdb;
  EXPECT_EQ(std::count(vdb.begin(), vdb.end(), '\n'), 1) << vdb;
  EXPECT_FALSE(std::filesystem::exists(dir + "/s.vdb"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/s.vdb.tmp"));
}

}  // namespace
}  // namespace lm
