// Mesh readers and writers on valid input: round trips, ASCII/binary detection, multi-solid STL, OBJ forms.
#include "levelmorph/mesh_io.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "levelmorph/error.h"
#include "test_support.h"

namespace lm {
namespace {

void writeText(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// ASCII STL of `m`, one solid, coordinates printed exactly (17 significant digits).
std::string asciiStl(const TriMesh& m, const std::string& name) {
  std::ostringstream s;
  s.precision(17);
  s << "solid " << name << "\n";
  for (const auto& t : m.triangles) {
    s << "  facet normal 0 0 0\n    outer loop\n";
    for (int32_t i : t)
      s << "      vertex " << m.vertices[i].x << " " << m.vertices[i].y << " " << m.vertices[i].z << "\n";
    s << "    endloop\n  endfacet\n";
  }
  s << "endsolid " << name << "\n";
  return s.str();
}

// Binary STL bytes with the given 80-byte header text.
std::string binaryStl(const TriMesh& m, const std::string& header) {
  std::string out(80, ' ');
  out.replace(0, header.size(), header);
  auto put32 = [&](uint32_t v) {
    for (int b = 0; b < 4; ++b) out += char((v >> (8 * b)) & 0xff);
  };
  put32(uint32_t(m.triangles.size()));
  for (const auto& t : m.triangles) {
    for (int k = 0; k < 3; ++k) put32(0);
    for (int32_t i : t)
      for (int k = 0; k < 3; ++k) put32(std::bit_cast<uint32_t>(float(m.vertices[i][k])));
    out += std::string(2, '\0');
  }
  return out;
}

// Triangle t's corners as positions: readers renumber vertices, so tests compare geometry.
std::array<Vec3, 3> corners(const TriMesh& m, size_t t) {
  return {m.vertices[m.triangles[t][0]], m.vertices[m.triangles[t][1]], m.vertices[m.triangles[t][2]]};
}

void expectSameTriangles(const TriMesh& a, const TriMesh& b, double tol) {
  ASSERT_EQ(a.triangleCount(), b.triangleCount());
  for (size_t t = 0; t < a.triangleCount(); ++t) {
    auto ca = corners(a, t), cb = corners(b, t);
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(ca[c][k], cb[c][k], tol) << "triangle " << t << " corner " << c;
  }
}

TEST(MeshIo, BinaryStlRoundTrip) {
  const std::string dir = test::tempDir("stl_rt");
  const TriMesh sphere = test::uvSphere(1.3, {0.1, 0.2, -0.3}, 400);
  const std::string path = dir + "/sphere.stl";
  writeStl(path, sphere);

  const std::string bytes = readBytes(path);
  EXPECT_EQ(bytes.size(), 84 + 50 * sphere.triangleCount());
  EXPECT_NE(bytes.compare(0, 5, "solid"), 0) << "a binary header starting with 'solid' confuses other readers";
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));

  const TriMesh back = readStl(path);
  EXPECT_EQ(back.vertexCount(), sphere.vertexCount()) << "welding restores the shared vertices";
  // Binary STL stores float32: coordinates of magnitude < 2 round by at most 2^-23 ~ 1.2e-7.
  expectSameTriangles(back, sphere, 2.5e-7);

  // Stored normals are unit length and outward (the sphere is convex around its centre).
  for (size_t t = 0; t < sphere.triangleCount(); ++t) {
    float n[3];
    std::memcpy(n, bytes.data() + 84 + 50 * t, sizeof n);
    Vec3 normal{n[0], n[1], n[2]};
    auto c = corners(sphere, t);
    EXPECT_NEAR(length(normal), 1.0, 1e-6) << t;  // float32 rounding of a unit vector
    EXPECT_GT(dot(normal, (c[0] + c[1] + c[2]) / 3 - Vec3{0.1, 0.2, -0.3}), 0) << t;
  }
}

TEST(MeshIo, ObjRoundTripIsExact) {
  const std::string dir = test::tempDir("obj_rt");
  TriMesh m = test::uvSphere(0.7, {1e3 / 3, -2.0 / 7, 1e-5}, 300);
  m.vertices.push_back({1.0 / 3, 0, 0});  // an unreferenced vertex survives too
  writeObj(dir + "/m.obj", m);
  const TriMesh back = readObj(dir + "/m.obj");
  // Tolerance 0: coordinates are written in shortest round-trip form, so they parse back bit for bit.
  ASSERT_EQ(back.vertices.size(), m.vertices.size());
  for (size_t v = 0; v < m.vertices.size(); ++v) EXPECT_EQ(back.vertices[v], m.vertices[v]) << v;
  EXPECT_EQ(back.triangles, m.triangles);
}

TEST(MeshIo, AsciiStlIsExactAndWelded) {
  const std::string dir = test::tempDir("stl_ascii");
  const TriMesh box = test::boxMesh({-1.5, 0.25, 3}, {2.0 / 3, 1, 4.125});
  writeText(dir + "/box.stl", asciiStl(box, "my box"));
  const TriMesh back = readStl(dir + "/box.stl");
  EXPECT_EQ(back.vertexCount(), 8u);
  // Tolerance 0: ASCII is parsed as double and the text has 17 significant digits.
  expectSameTriangles(back, box, 0.0);
}

TEST(MeshIo, MultiSolidAsciiStlIsTheUnion) {
  const std::string dir = test::tempDir("stl_multi");
  const TriMesh a = test::boxMesh({0, 0, 0}, {1, 1, 1}), b = test::boxMesh({2, 0, 0}, {3, 1, 1});
  const TriMesh c = test::boxMesh({0, 0, 0}, {1, 1, 2});  // shares 4 corners with a
  writeText(dir + "/three.stl", asciiStl(a, "a") + asciiStl(b, "b") + "\n\n" + asciiStl(c, "c"));
  const TriMesh back = readStl(dir + "/three.stl");
  TriMesh expected = a;
  expected.append(b);
  expected.append(c);
  expectSameTriangles(back, expected, 0.0);  // exact: see AsciiStlIsExactAndWelded
  EXPECT_EQ(back.vertexCount(), 8u + 8u + 4u) << "corners shared between solids are welded";
}

TEST(MeshIo, AsciiStlVariants) {
  // Upper-case keywords, CRLF, tabs, '+' signs and exponents, a solid without a name.
  const std::string text =
      "SOLID\r\nFACET NORMAL 0 0 +1\r\n\tOUTER LOOP\r\n\t\tVERTEX 0 0 0\r\n\t\tVERTEX +1e0 0 0\r\n"
      "\t\tVERTEX 0 1.0E+0 -0\r\n\tENDLOOP\r\nENDFACET\r\nENDSOLID\r\n";
  const TriMesh m = parseStl(text.data(), text.size(), "v.stl");
  ASSERT_EQ(m.triangleCount(), 1u);
  EXPECT_EQ(m.vertices[m.triangles[0][1]], (Vec3{1, 0, 0}));
  EXPECT_EQ(m.vertices[m.triangles[0][2]], (Vec3{0, 1, 0}));
}

TEST(MeshIo, BinaryStlMayStartWithSolid) {
  const TriMesh box = test::boxMesh({0, 0, 0}, {1, 2, 3});
  const std::string bytes = binaryStl(box, "solid but actually binary");
  const TriMesh m = parseStl(bytes.data(), bytes.size(), "b.stl");
  expectSameTriangles(m, box, 0.0);  // exact: the box corners are representable in float32
}

TEST(MeshIo, DegenerateTrianglesAreKept) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 0, 1}, {2, 2, 2}};
  const std::string bytes = binaryStl(m, "degenerate");
  const TriMesh back = parseStl(bytes.data(), bytes.size(), "d.stl");
  ASSERT_EQ(back.triangleCount(), 3u);
  EXPECT_EQ(back.triangles[1][0], back.triangles[1][1]);
  EXPECT_EQ(back.triangles[2][0], back.triangles[2][2]);
}

TEST(MeshIo, WeldTreatsSignedZerosAsOnePosition) {
  const std::string text =
      "solid z\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
      "facet normal 0 0 1\nouter loop\nvertex -0 -0 -0\nvertex 0 1 0\nvertex -1 0 0\nendloop\nendfacet\nendsolid z\n";
  const TriMesh m = parseStl(text.data(), text.size(), "z.stl");
  EXPECT_EQ(m.vertexCount(), 4u);
  EXPECT_EQ(m.triangles[0][0], m.triangles[1][0]);
}

TEST(MeshIo, ObjForms) {
  const std::string text =
      "# a comment\nmtllib x.mtl\no thing\n"
      "v 0 0 0\nv 1 0 0 1.0\nv 1 1 0 0.5 0.5 0.5\nv 0 1 0\n"
      "vt 0 0\nvn 0 0 1\ng group\nusemtl m\ns off\n"
      "f 1/1/1 2/1/1 3/1/1 4/1/1   # a quad\n"
      "f -4//1 -3//1 -1//1\n"
      "f 1/1 3/1 5\n"  // forward reference to a vertex defined later
      "v 0.5 0.5 1\n"
      "f 1 2 3 4 5\n"  // pentagon: fan of 3
      "l 1 2\n";
  const TriMesh m = parseObj(text.data(), text.size(), "f.obj");
  ASSERT_EQ(m.vertexCount(), 5u);
  EXPECT_EQ(m.vertices[1], (Vec3{1, 0, 0}));
  const std::vector<std::array<int32_t, 3>> expected = {{0, 1, 2}, {0, 2, 3}, {0, 1, 3}, {0, 2, 4},
                                                        {0, 1, 2}, {0, 2, 3}, {0, 3, 4}};
  EXPECT_EQ(m.triangles, expected);
}

TEST(MeshIo, DispatchOnExtension) {
  const std::string dir = test::tempDir("dispatch");
  const TriMesh box = test::boxMesh({0, 0, 0}, {1, 1, 1});
  writeMesh(dir + "/a.STL", box);
  writeMesh(dir + "/a.Obj", box);
  EXPECT_EQ(readMesh(dir + "/a.STL").triangleCount(), 12u);
  EXPECT_EQ(readMesh(dir + "/a.Obj").triangleCount(), 12u);
  EXPECT_THROW(readMesh(dir + "/a.ply"), Error);
  EXPECT_THROW(writeMesh(dir + "/a.ply", box), Error);
  EXPECT_FALSE(std::filesystem::exists(dir + "/a.ply"));
}

}  // namespace
}  // namespace lm
