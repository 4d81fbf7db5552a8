// Bad input and failing writes: every case must throw lm::Error naming the file, on one line, and a
// failed write must leave nothing at the target path.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/vdb_io.h"
#include "levelmorph/vtk_io.h"
#include "test_support.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

void writeText(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// Runs f, which must throw lm::Error whose message names `source` and contains `fragment`.
void expectError(const std::function<void()>& f, const std::string& source, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "no lm::Error for " << source << " (expected '" << fragment << "')";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.source(), source);
    EXPECT_NE(what.find(source), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
  }
}

std::string binaryHeader(uint32_t count) {
  std::string s(80, ' ');
  for (int b = 0; b < 4; ++b) s += char((count >> (8 * b)) & 0xff);
  return s;
}

std::string floatBytes(float v) {
  const auto u = std::bit_cast<uint32_t>(v);
  std::string s;
  for (int b = 0; b < 4; ++b) s += char((u >> (8 * b)) & 0xff);
  return s;
}

// One binary STL triangle record whose first coordinate is `x`.
std::string record(float x) {
  std::string r(12, '\0');
  r += floatBytes(x) + std::string(32, '\0');
  return r + std::string(2, '\0');
}

const char* kFacet = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n";

class MeshErrors : public ::testing::Test {
 protected:
  std::string dir = test::tempDir("mesh_errors");
  std::string file(const std::string& name, const std::string& content) {
    const std::string p = dir + "/" + name;
    writeText(p, content);
    return p;
  }
  void stlError(const std::string& name, const std::string& content, const std::string& fragment) {
    const std::string p = file(name, content);
    expectError([&] { readStl(p); }, p, fragment);
  }
  void objError(const std::string& name, const std::string& content, const std::string& fragment) {
    const std::string p = file(name, content);
    expectError([&] { readObj(p); }, p, fragment);
  }
};

TEST_F(MeshErrors, TruncatedBinaryStl) {
  std::string s = binaryHeader(1000);
  for (int t = 0; t < 12; ++t) s += record(1.0f);
  stlError("trunc.stl", s + "xyz", "truncated binary STL: header says 1000 triangles but file holds 12");
}

TEST_F(MeshErrors, BinaryStlWithTrailingBytes) {
  stlError("long.stl", binaryHeader(1) + record(1.0f) + "junk", "size mismatch");
}

TEST_F(MeshErrors, GarbageStl) {
  std::mt19937 rng(7);
  std::string junk(37, '\0');
  for (char& c : junk) c = char(rng());
  stlError("short_junk.stl", junk, "not an STL file");
  junk.resize(5000);
  for (char& c : junk) c = char(rng());
  stlError("junk.stl", junk, "binary STL");
  stlError("text.stl", "hello world, this is not a mesh", "not an STL file");
  stlError("bad_ascii.stl", std::string("solid x\n") + "facet normal 0 0 1\nouter loop\nvertex 0 zero 0\n", "line 4");
  stlError("wrong_kw.stl", std::string("solid x\n") + kFacet + "fracet\nendsolid\n", "expected 'facet' or 'endsolid'");
}

TEST_F(MeshErrors, TruncatedAsciiStl) {
  const std::string full = std::string("solid x\n") + kFacet + "endsolid x\n";
  stlError("cut_mid.stl", full.substr(0, full.find("vertex 1")), "unexpected end of file");
  stlError("no_end.stl", full.substr(0, full.find("endsolid")), "unexpected end of file");
}

TEST_F(MeshErrors, EmptyFile) {
  stlError("empty.stl", "", "empty file");
  objError("empty.obj", "", "empty file");
}

TEST_F(MeshErrors, NonFiniteCoordinates) {
  stlError("nan_bin.stl", binaryHeader(1) + record(std::nanf("")), "non-finite");
  stlError("inf_bin.stl", binaryHeader(1) + record(INFINITY), "non-finite");
  stlError("nan_ascii.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex nan 0 0\n", "non-finite");
  stlError("inf_ascii.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 -inf 0\n", "non-finite");
  objError("nan.obj", "v 0 0 0\nv 1 NaN 0\nv 0 1 0\nf 1 2 3\n", "line 2: vertex has a non-finite coordinate");
  objError("inf.obj", "v 0 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "non-finite");
  objError("overflow.obj", "v 0 0 1e999\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: bad vertex coordinate");
}

TEST_F(MeshErrors, ZeroTriangles) {
  stlError("zero_bin.stl", binaryHeader(0), "zero triangles");
  stlError("zero_ascii.stl", "solid nothing\nendsolid nothing\n", "zero triangles");
  objError("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces");
}

TEST_F(MeshErrors, BadObjIndices) {
  const std::string v = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  objError("big.obj", v + "f 1 2 4\n", "line 4: face index 4 is out of range (the file has 3 vertices)");
  objError("neg.obj", v + "f -1 -2 -4\n", "relative face index -4 is out of range");
  objError("zero_idx.obj", v + "f 0 1 2\n", "face index 0 is invalid");
  objError("huge.obj", v + "f 1 2 99999999999999999999\n", "bad face index");
  // -2^63: its negation overflows; it was read as another vertex.
  objError("min.obj", v + "f 1 2 -9223372036854775808\n", "relative face index -9223372036854775808 is out of range");
  objError("min1.obj", v + "f 1 2 -9223372036854775807\n", "is out of range");
  objError("text_idx.obj", v + "f 1 2 x\n", "bad face index 'x'");
  objError("two.obj", v + "f 1 2\n", "a face needs at least 3");
  objError("short_v.obj", "v 0 0\n", "vertex needs 3 coordinates");
}

TEST_F(MeshErrors, MissingOrUnreadableFile) {
  const std::string missing = dir + "/nope.stl";
  expectError([&] { readStl(missing); }, missing, "does not exist");
  expectError([&] { readObj(dir + "/nope.obj"); }, dir + "/nope.obj", "does not exist");
  expectError([&] { readMesh(missing); }, missing, "does not exist");
  expectError([&] { readVdb(dir + "/nope.vdb"); }, dir + "/nope.vdb", "does not exist");
  fs::create_directory(dir + "/folder.stl");
  expectError([&] { readStl(dir + "/folder.stl"); }, dir + "/folder.stl", "is a directory");
  const std::string locked = file("locked.stl", std::string("solid x\n") + kFacet + "endsolid\n");
  fs::permissions(locked, fs::perms::none);
  if (geteuid() != 0) {  // root reads regardless of permission bits
    expectError([&] { readStl(locked); }, locked, "permission denied");
  }
  fs::permissions(locked, fs::perms::owner_all);
}

// Inputs without an end: the readers read until memory ran out. They take regular files only.
TEST_F(MeshErrors, EndlessInputsAreRefused) {
  for (const char* name : {"zero.stl", "zero.obj", "zero.vdb"}) fs::create_symlink("/dev/zero", dir + "/" + name);
  expectError([&] { readStl(dir + "/zero.stl"); }, dir + "/zero.stl", "device, not a regular file");
  expectError([&] { readMesh(dir + "/zero.obj"); }, dir + "/zero.obj", "device, not a regular file");
  expectError([&] { readVdb(dir + "/zero.vdb"); }, dir + "/zero.vdb", "device, not a regular file");
  // A fifo nobody writes to: refused at once, not waited on.
  for (const char* name : {"fifo.stl", "fifo.vdb"}) ASSERT_EQ(mkfifo((dir + "/" + name).c_str(), 0600), 0);
  expectError([&] { readStl(dir + "/fifo.stl"); }, dir + "/fifo.stl", "pipe, not a regular file");
  expectError([&] { readVdb(dir + "/fifo.vdb"); }, dir + "/fifo.vdb", "pipe, not a regular file");
}

// Every prefix and many byte flips of valid files: the parsers either succeed or throw lm::Error.
TEST_F(MeshErrors, MutatedInputNeverEscapesAsAnythingElse) {
  TriMesh box = test::boxMesh({0, 0, 0}, {1, 1, 1});
  writeStl(dir + "/b.stl", box);
  writeObj(dir + "/b.obj", box);
  std::string ascii = std::string("solid x\n") + kFacet + kFacet + "endsolid x\n";
  std::ifstream sb(dir + "/b.stl", std::ios::binary), so(dir + "/b.obj", std::ios::binary);
  const std::string bin{std::istreambuf_iterator<char>(sb), {}}, obj{std::istreambuf_iterator<char>(so), {}};
  std::mt19937 rng(11);
  auto tryParse = [](const std::string& s, bool stl) {
    try {
      stl ? parseStl(s.data(), s.size(), "m") : parseObj(s.data(), s.size(), "m");
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  };
  const std::vector<std::pair<std::string, bool>> inputs = {{bin, true}, {ascii, true}, {obj, false}};
  for (const auto& [src, stl] : inputs) {
    for (size_t n = 0; n <= src.size(); ++n) tryParse(src.substr(0, n), stl);
    for (int trial = 0; trial < 2000; ++trial) {
      std::string s = src;
      for (int flips = 1 + int(rng() % 4); flips > 0; --flips) s[rng() % s.size()] = char(rng());
      tryParse(s, stl);
    }
  }
}

// --- writers ---

class FailingWrites : public MeshErrors {
 protected:
  TriMesh box = test::boxMesh({0, 0, 0}, {1, 1, 1});
  void expectNoFile(const std::string& p) {
    EXPECT_FALSE(fs::exists(p)) << p;
    EXPECT_FALSE(fs::exists(atomicTmpPath(p))) << p;
  }
};

TEST_F(FailingWrites, MissingDirectory) {
  SdfGrid grid({0, 0, 0}, 0.1, {1, 1, 1});
  const std::string base = dir + "/no/such/dir/out";
  expectError([&] { writeStl(base + ".stl", box); }, base + ".stl", "does not exist");
  expectError([&] { writeObj(base + ".obj", box); }, base + ".obj", "does not exist");
  expectError([&] { writeVtp(base + ".vtp", box); }, base + ".vtp", "does not exist");
  expectError([&] { writeVti(base + ".vti", grid); }, base + ".vti", "does not exist");
  expectError([&] { writeVdb(base + ".vdb", grid); }, base + ".vdb", "does not exist");
  for (const char* ext : {".stl", ".obj", ".vtp", ".vti", ".vdb"}) expectNoFile(base + ext);
}

TEST_F(FailingWrites, TargetIsADirectory) {
  fs::create_directory(dir + "/taken.stl");
  expectError([&] { writeStl(dir + "/taken.stl", box); }, dir + "/taken.stl", "is a directory");
  EXPECT_TRUE(fs::is_directory(dir + "/taken.stl"));
  EXPECT_FALSE(fs::exists(dir + "/taken.stl.tmp"));
}

TEST_F(FailingWrites, InvalidMeshWritesNothing) {
  TriMesh bad = box;
  bad.triangles.push_back({0, 1, 8});
  const std::vector<std::pair<std::string, std::function<void(const std::string&)>>> writers = {
      {"/bad.stl", [&](const std::string& p) { writeStl(p, bad); }},
      {"/bad.obj", [&](const std::string& p) { writeObj(p, bad); }},
      {"/bad.vtp", [&](const std::string& p) { writeVtp(p, bad); }}};
  for (const auto& w : writers) {
    const std::string p = dir + w.first;
    expectError([&] { w.second(p); }, p, "references vertex 8");
    expectNoFile(p);
  }
  TriMesh nan = box;
  nan.vertices[3].y = std::nan("");
  expectError([&] { writeStl(dir + "/nan.stl", nan); }, dir + "/nan.stl", "non-finite");
  expectNoFile(dir + "/nan.stl");
  TriMesh huge = box;
  huge.vertices[0].x = 1e300;
  expectError([&] { writeStl(dir + "/huge.stl", huge); }, dir + "/huge.stl", "float32 range");
  expectNoFile(dir + "/huge.stl");
}

// A full disk: "<path>.tmp" is a link to /dev/full, where every write that reaches the device fails
// (ENOSPC). Each writer must report it naming the output, leave nothing at the path and remove the link.
TEST_F(FailingWrites, FullDiskIsAnErrorForEveryFormat) {
  const SdfGrid grid =
      test::analyticGrid([](const Vec3& p) { return length(p) - 0.5; }, {{-1, -1, -1}, {1, 1, 1}}, 0.05);
  const std::vector<std::pair<std::string, std::function<void(const std::string&)>>> writers = {
      {"/full.stl", [&](const std::string& p) { writeStl(p, box); }},
      {"/full.obj", [&](const std::string& p) { writeObj(p, box); }},
      {"/full.vtp", [&](const std::string& p) { writeVtp(p, box); }},
      {"/full.vti", [&](const std::string& p) { writeVti(p, grid); }},
      {"/full.vdb", [&](const std::string& p) { writeVdb(p, grid); }},  // was reported written
      {"/full.json", [&](const std::string& p) { writeStreamAtomically(p, [](std::ostream& o) { o << "{}\n"; }); }}};
  for (const auto& [name, write] : writers) {
    SCOPED_TRACE(name);
    const std::string p = dir + name;
    fs::create_symlink("/dev/full", atomicTmpPath(p));
    expectError([&] { write(p); }, p, "no space left on device");
    EXPECT_FALSE(fs::exists(fs::symlink_status(p))) << p;
    EXPECT_FALSE(fs::exists(fs::symlink_status(atomicTmpPath(p)))) << p;
  }
}

// The same on a real file system that fills up part-way through the file.
TEST_F(FailingWrites, SmallFilesystemFillsUp) {
  test::SmallFilesystem fs64k(64 << 10);
  if (fs64k.path().empty()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
  const TriMesh sphere = test::uvSphere(0.5, {0, 0, 0}, 20000);  // 1 MB as binary STL
  const SdfGrid grid =
      test::analyticGrid([](const Vec3& p) { return length(p) - 0.5; }, {{-1, -1, -1}, {1, 1, 1}}, 0.01);
  const std::string base = fs64k.path() + "/big";
  expectError([&] { writeStl(base + ".stl", sphere); }, base + ".stl", "no space left on device");
  expectError([&] { writeVtp(base + ".vtp", sphere); }, base + ".vtp", "no space left on device");
  expectError([&] { writeVdb(base + ".vdb", grid); }, base + ".vdb", "no space left on device");
  expectError([&] { writeVti(base + ".vti", grid); }, base + ".vti", "no space left on device");
  EXPECT_TRUE(fs::is_empty(fs64k.path()));  // no final file, no tmp file
}

TEST_F(FailingWrites, FailureKeepsThePreviousFile) {
  const std::string p = file("keep.txt", "previous");
  expectError(
      [&] {
        writeStreamAtomically(p, [](std::ostream& o) {
          o << "half";
          throw std::runtime_error("boom\nx");
        });
      },
      p, "write failed: boom x");
  std::ifstream in(p);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "previous");
  EXPECT_FALSE(fs::exists(atomicTmpPath(p)));
  writeStreamAtomically(p, [](std::ostream& o) { o << "new"; });
  std::ifstream in2(p);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in2), {}), "new");
}

}  // namespace
}  // namespace lm
