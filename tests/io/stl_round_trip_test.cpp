// stlRoundTrip: the mesh readStl would return for what writeStl writes, without the file.
#include <gtest/gtest.h>

#include <string>

#include "levelmorph/mesh_io.h"
#include "test_support.h"

namespace lm {
namespace {

// Coordinates that float32 cannot hold, and two corners that round to the same float (welded by the
// reader): the in-memory copy must round and weld exactly as the file does, in every coordinate.
TEST(StlRoundTrip, EqualsReadingTheWrittenFile) {
  TriMesh m = test::uvSphere(0.37, {0.1234567891234, -0.2345678912345, 0.3456789123456}, 400);
  m.vertices.push_back(m.vertices[0] + Vec3{1e-12, -1e-12, 1e-12});  // a corner the float32 store merges
  m.triangles.push_back({int32_t(m.vertices.size() - 1), m.triangles[0][1], m.triangles[0][2]});
  const std::string path = test::tempDir("stl_round_trip") + "/m.stl";
  writeStl(path, m);
  const TriMesh file = readStl(path);
  const TriMesh mem = stlRoundTrip(m);
  ASSERT_EQ(mem.vertices.size(), file.vertices.size());
  ASSERT_EQ(mem.triangles, file.triangles);
  for (size_t i = 0; i < mem.vertices.size(); ++i) {
    EXPECT_EQ(mem.vertices[i].x, file.vertices[i].x) << i;
    EXPECT_EQ(mem.vertices[i].y, file.vertices[i].y) << i;
    EXPECT_EQ(mem.vertices[i].z, file.vertices[i].z) << i;
  }
  EXPECT_LT(mem.vertices.size(), m.vertices.size());  // the duplicate corner was welded
}

}  // namespace
}  // namespace lm
