// The command line as a user meets it: one-line errors naming the input, non-zero exits, no partial
// output; and the kernel commands end to end.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "levelmorph/mesh_check.h"
#include "levelmorph/mesh_io.h"
#include "test_support.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

void writeBytes(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

// Runs the CLI and checks a failure is reported the way users rely on.
void expectOneLineError(const std::string& args, const std::string& mustName, const std::string& mustSay = "") {
  std::string out;
  const int rc = test::runCli(args, &out);
  EXPECT_NE(rc, 0) << args;
  EXPECT_LT(rc, 3) << "crash or internal error: " << out;
  ASSERT_FALSE(out.empty());
  EXPECT_EQ(out.find('\n'), out.size() - 1) << "not one line: " << out;
  EXPECT_EQ(out.rfind("levelmorph: ", 0), 0u) << out;
  EXPECT_NE(out.find(mustName), std::string::npos) << out;
  if (!mustSay.empty()) {
    EXPECT_NE(out.find(mustSay), std::string::npos) << out;
  }
}

class Cli : public ::testing::Test {
 protected:
  std::string dir = test::tempDir("cli");
  std::string p(const std::string& name) const { return dir + "/" + name; }
};

TEST_F(Cli, BadMeshFilesGiveOneLineErrorsAndNoOutput) {
  writeBytes(p("empty.stl"), "");
  writeBytes(p("garbage.stl"), std::string("\x01\x02\x03 this is not an stl at all", 30));
  std::string truncated(84, ' ');
  const uint32_t n = 1000;
  std::memcpy(&truncated[80], &n, 4);
  writeBytes(p("truncated.stl"), truncated + std::string(100, '\0'));
  writeBytes(p("nan.stl"),
             "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 nan\nvertex 0 1 0\n"
             "endloop\nendfacet\nendsolid x\n");
  writeBytes(p("inf.obj"), "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n");
  writeBytes(p("none.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  for (const char* f : {"empty.stl", "garbage.stl", "truncated.stl", "nan.stl", "inf.obj", "none.obj"}) {
    SCOPED_TRACE(f);
    expectOneLineError("voxelize " + p(f) + " -o " + p("out.vdb"), f);
    EXPECT_FALSE(fs::exists(p("out.vdb")));
    EXPECT_FALSE(fs::exists(p("out.vdb.tmp")));
  }
  expectOneLineError("voxelize " + p("missing.stl") + " -o " + p("out.vdb"), "missing.stl");
  // Inputs without an end were read until memory ran out, and the message blamed the resolution.
  fs::create_symlink("/dev/zero", p("zero.stl"));
  expectOneLineError("voxelize " + p("zero.stl") + " -o " + p("out.vdb"), "zero.stl", "not a regular file");
  ASSERT_EQ(mkfifo(p("fifo.obj").c_str(), 0600), 0);
  expectOneLineError("extract " + p("fifo.obj") + " -o " + p("out.stl"), "fifo.obj", "not a regular file");
  // Only degenerate triangles: the box is a point, which was reported as "bounding box is empty".
  writeBytes(p("flat.stl"),
             "solid x\nfacet normal 0 0 1\nouter loop\nvertex 1 1 1\nvertex 1 1 1\nvertex 1 1 1\n"
             "endloop\nendfacet\nendsolid x\n");
  expectOneLineError("voxelize " + p("flat.stl") + " -o " + p("out.vdb"), "flat.stl", "degenerate");
  expectOneLineError("morph " + p("flat.stl") + " sphere:r=1 -o " + p("m"), "flat.stl", "degenerate");
  EXPECT_FALSE(fs::exists(p("out.vdb")));
  expectOneLineError("info " + p("truncated.stl"), "truncated.stl", "truncated");
}

TEST_F(Cli, ResolutionBeyondMemoryIsRefusedBeforeAllocating) {
  expectOneLineError("voxelize sphere:r=0.5 --res 200000 -o " + p("big.vdb"), "--res", "GiB");
  EXPECT_FALSE(fs::exists(p("big.vdb")));
}

TEST_F(Cli, BadSpecsAndOptionsNameTheProblem) {
  expectOneLineError("voxelize sphere:radius=1 -o " + p("s.vdb"), "sphere:radius=1", "radius");
  expectOneLineError("voxelize sphere:r=-1 -o " + p("s.vdb"), "sphere");
  expectOneLineError("voxelize sphere:r=0.5 -o " + p("s.xyz"), "s.xyz", "format");
  expectOneLineError("voxelize sphere:r=0.5 -o " + p("no/such/dir/s.vdb"), "s.vdb");
  std::string out;
  EXPECT_EQ(test::runCli("voxelize sphere:r=0.5 --res 1 -o " + p("s.vdb"), &out), 2) << out;  // parse error
  // An unknown primitive was taken for a file name: "unknown mesh format ''".
  expectOneLineError("voxelize blob:r=1 -o " + p("s.vdb"), "blob:r=1", "unknown primitive 'blob' (known: sphere");
  // NaN passed the range checks and ran at the default resolution; 0 printed a 310-digit bound.
  for (const char* bad : {"nan", "inf", "-inf", "0", "-1", "1e999", "x"}) {
    SCOPED_TRACE(bad);
    expectOneLineError("voxelize sphere:r=0.5 --voxel " + std::string(bad) + " -o " + p("s.vdb"), "--voxel");
    EXPECT_LT(test::runCli("voxelize sphere:r=0.5 --voxel " + std::string(bad) + " -o " + p("s.vdb"), &out), 3);
    EXPECT_LT(out.size(), 120u) << out;
  }
  expectOneLineError("voxelize sphere:r=0.5 --band nan -o " + p("s.vdb"), "--band", "from 1 to 64");
  expectOneLineError("morph sphere:r=0.5 box:size=1 --tolerance nan -o " + p("m"), "--tolerance");
  expectOneLineError("morph sphere:r=0.5 box:size=1 --cfl nan -o " + p("m"), "--cfl");
  expectOneLineError("morph sphere:r=0.5 box:size=1 --max-steps 0 -o " + p("m"), "--max-steps");
  EXPECT_LT(out.size(), 120u) << out;
  EXPECT_FALSE(fs::exists(p("s.vdb")));
  EXPECT_FALSE(fs::exists(p("m")));
  // Sizes OpenVDB cannot store were reported as a failed write ("Non-zero scale values required").
  expectOneLineError("voxelize sphere:r=1e-6 -q -o " + p("tiny.vdb"), "tiny.vdb", "below the smallest OpenVDB stores");
  EXPECT_FALSE(fs::exists(p("tiny.vdb")));
}

// Tiny and huge sizes and coordinates (issue 14, item 8) came out as OpenVDB's "Non-zero scale values
// required" or "Inversion of singular 4x4 matrix", shown as a failed write of the output.
TEST_F(Cli, SizesAndCoordinatesOutOfRangeNameTheParameter) {
  struct Case {
    std::string spec, name, say;
  };
  const std::vector<Case> cases = {
      {"sphere:r=0.5,at=1e15,0,0", "sphere:r=0.5,at=1e15,0,0", "translation (at=) 1e+15,0,0 is out of range"},
      {"sphere:r=1e300", "sphere:r=1e300", "parameter 'r' = 1e+300 is out of range"},
      {"sphere:r=1e-300", "sphere:r=1e-300", "parameter 'r' = 1e-300 is out of range"},
      {"box:size=1e-12,1,1", "box:size=1e-12,1,1", "parameter 'size'"},
      {"cylinder:r=0.5,h=1e10", "cylinder:r=0.5,h=1e10", "parameter 'h'"},
      {"torus:R=1e12,r=1", "torus:R=1e12,r=1", "parameter 'R'"},
      {"sphere:r=1,scale=1e-12", "sphere:r=1,scale=1e-12", "scale = 1e-12 is out of range"},
      {"sphere:r=1,at=0,-2e9,0", "sphere:r=1,at=0,-2e9,0", "coordinates must lie within"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.spec);
    expectOneLineError("voxelize " + c.spec + " -o " + p("s.vdb"), c.name, c.say);
    expectOneLineError("morph sphere:r=0.5 " + c.spec + " -o " + p("m"), c.name, c.say);
  }
  // In range, but the voxel is below what the coordinates' digits resolve.
  expectOneLineError("voxelize sphere:r=1,at=1e8,0,0 --voxel 1e-4 -o " + p("s.vdb"), "--voxel",
                     "too fine for coordinates");
  writeBytes(p("far.obj"),
             "v 1e12 0 0\nv 1e12 1 0\nv 1e12 0 1\nv 1.000000000001e12 0 0\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n");
  expectOneLineError("voxelize " + p("far.obj") + " -o " + p("s.vdb"), "--res",
                     "too fine for coordinates as large as 1e+12");
  EXPECT_FALSE(fs::exists(p("s.vdb")));
  EXPECT_FALSE(fs::exists(p("m")));
  // The edges of the range still work.
  std::string out;
  EXPECT_EQ(test::runCli("voxelize sphere:r=0.5,at=1e4,0,0 --res 16 -q -o " + p("ok.vti"), &out), 0) << out;
}

// A morph whose .vdb frames fill the disk fails, naming the file, and leaves neither DIR nor DIR.partial.
TEST_F(Cli, MorphOnAFullDiskFailsAndLeavesNothing) {
  test::SmallFilesystem small(256 << 10);
  if (small.path().empty()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
  const std::string dir = small.path() + "/m";
  expectOneLineError("morph sphere:r=0.5 box:size=0.8 --res 60 --frames 5 --formats vdb -q -o " + dir, "frame_",
                     "no space left on device");
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_FALSE(fs::exists(dir + ".partial"));
}

TEST_F(Cli, VoxelizeExtractInfoRoundTrip) {
  std::string out;
  ASSERT_EQ(test::runCli("voxelize torus:R=0.35,r=0.12 -q -o " + p("t.vdb"), &out), 0) << out;
  ASSERT_EQ(test::runCli("extract " + p("t.vdb") + " -o " + p("t.stl"), &out), 0) << out;
  ASSERT_EQ(test::runCli("info " + p("t.stl"), &out), 0) << out;
  EXPECT_NE(out.find("watertight: yes"), std::string::npos) << out;
  EXPECT_NE(out.find("genus: 1"), std::string::npos) << out;
  // STL -> grid -> STL: the extracted torus voxelized again and extracted keeps its volume (0.1%:
  // both passes are at N = 100 and the surface moves by far less than a voxel).
  ASSERT_EQ(test::runCli("extract " + p("t.stl") + " -q -o " + p("t2.stl"), &out), 0) << out;
  const MeshStats a = analyse(readStl(p("t.stl"))), b = analyse(readStl(p("t2.stl")));
  EXPECT_NEAR(b.volume, a.volume, 1e-3 * a.volume);
  EXPECT_EQ(b.genus, 1);
  // The field for ParaView.
  ASSERT_EQ(test::runCli("voxelize box:size=0.8 -q -o " + p("b.vti"), &out), 0) << out;
  EXPECT_GT(fs::file_size(p("b.vti")), 1000u);
  // ... which levelmorph reads back, as it does every grid it writes.
  ASSERT_EQ(test::runCli("extract " + p("b.vti") + " -o " + p("b.stl"), &out), 0) << out;
  EXPECT_NEAR(analyse(readStl(p("b.stl"))).volume, 0.512, 0.01) << out;
  ASSERT_EQ(test::runCli("info " + p("b.vti"), &out), 0) << out;
  EXPECT_NE(out.find("grid: "), std::string::npos) << out;
}

TEST_F(Cli, AnchoredLatticeHoldsTheAnchorAsASample) {
  // --anchor: the grid's first sample (printed as the domain's low corner) lies on the anchor's lattice,
  // whole voxels of h = 0.05 from the anchor (0.01, 0.02, 0.03); without it the corner follows the shape's
  // box and the block rounding instead.
  std::string out;
  ASSERT_EQ(test::runCli("voxelize sphere:r=0.5 --voxel 0.05 --anchor 0.01,0.02,0.03 -q -o " + p("a.vti"), &out), 0)
      << out;
  const size_t at = out.find("domain: [");
  ASSERT_NE(at, std::string::npos) << out;
  double lo[3] = {0, 0, 0};
  ASSERT_EQ(std::sscanf(out.c_str() + at, "domain: [%lf, %lf, %lf]", &lo[0], &lo[1], &lo[2]), 3) << out;
  const double anchor[3] = {0.01, 0.02, 0.03};
  for (int a = 0; a < 3; ++a) {
    const double k = (lo[a] - anchor[a]) / 0.05;
    EXPECT_NEAR(k, std::round(k), 1e-4) << out;  // the corner is printed with 6 digits
  }
  // Three coordinates, no fewer.
  EXPECT_NE(test::runCli("voxelize sphere:r=0.5 --voxel 0.05 --anchor 0.01,0.02 -q -o " + p("b.vti"), &out), 0);
}

TEST_F(Cli, MorphWritesACompleteFolder) {
  std::string out;
  ASSERT_EQ(test::runCli("morph sphere:r=0.5 box:size=0.8 --res 40 --frames 5 -q -o " + p("m"), &out), 0) << out;
  for (int n = 0; n < 5; ++n) {
    char name[64];
    std::snprintf(name, sizeof name, "m/frames/frame_%03d.stl", n);
    EXPECT_TRUE(fs::exists(p(name))) << name;
  }
  EXPECT_TRUE(fs::exists(p("m/morph.pvd")));
  EXPECT_TRUE(fs::exists(p("m/summary.json")));
  EXPECT_TRUE(fs::exists(p("m/summary.csv")));
  EXPECT_FALSE(fs::exists(p("m.partial")));
  EXPECT_NE(out.find("converged"), std::string::npos) << out;
}

// -o replaced whatever was there. It may replace only a folder an earlier morph wrote (it carries the
// marker), never anything else, nor a folder that holds an input.
TEST_F(Cli, MorphReplacesOnlyItsOwnOutput) {
  const std::string morph = "morph sphere:r=0.5 box:size=0.8 --res 24 --frames 3 -q ";
  auto unchanged = [](const std::string& path, const std::string& text) {
    std::ifstream in(path, std::ios::binary);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), text) << path;
  };
  fs::create_directory(p("notes"));
  writeBytes(p("notes/thesis.tex"), "months of work");
  expectOneLineError(morph + "-o " + p("notes"), p("notes"), "not a levelmorph morph output");
  unchanged(p("notes/thesis.tex"), "months of work");
  writeBytes(p("plain"), "a file");
  expectOneLineError(morph + "-o " + p("plain"), p("plain"), "not a levelmorph morph output");
  unchanged(p("plain"), "a file");
  // The folder that holds the inputs.
  fs::create_directory(p("in"));
  writeStl(p("in/box.stl"), test::boxMesh({-0.4, -0.4, -0.4}, {0.4, 0.4, 0.4}));
  expectOneLineError("morph sphere:r=0.5 " + p("in/box.stl") + " --res 24 --frames 3 -q -o " + p("in"), p("in"));
  EXPECT_TRUE(fs::exists(p("in/box.stl")));
  // DIR.old and DIR.partial are removed only when a morph wrote them.
  fs::create_directory(p("m.old"));
  writeBytes(p("m.old/keep"), "old");
  expectOneLineError(morph + "-o " + p("m"), p("m.old"), "not a levelmorph morph output");
  unchanged(p("m.old/keep"), "old");
  fs::rename(p("m.old"), p("m.partial"));
  expectOneLineError(morph + "-o " + p("m"), p("m.partial"), "not a levelmorph morph output");
  unchanged(p("m.partial/keep"), "old");
  fs::remove_all(p("m.partial"));
  // An empty folder (nothing to lose) is used, and an earlier morph's folder is replaced, twice over...
  std::string out;
  fs::create_directory(p("m"));
  ASSERT_EQ(test::runCli(morph + "-o " + p("m"), &out), 0) << out;
  ASSERT_EQ(test::runCli(morph + "-o " + p("m"), &out), 0) << out;
  EXPECT_TRUE(fs::exists(p("m/summary.json")));
  EXPECT_FALSE(fs::exists(p("m.old")));
  EXPECT_FALSE(fs::exists(p("m.partial")));
  // ... unless a frame of it is an input of the new one.
  expectOneLineError("morph " + p("m/frames/frame_001.stl") + " box:size=0.8 --res 24 --frames 3 -q -o " + p("m"),
                     p("m"), "holds the input");
  EXPECT_TRUE(fs::exists(p("m/frames/frame_001.stl")));
}

// Which frame files exist in DIR/frames for frames 0 .. count-1: "stl", "vtp", "vdb" joined by commas.
std::string frameFiles(const std::string& dir, int count) {
  std::string found;
  for (const char* ext : {"stl", "vtp", "vdb"}) {
    int present = 0;
    for (int n = 0; n < count; ++n) {
      char name[64];
      std::snprintf(name, sizeof name, "/frames/frame_%03d.%s", n, ext);
      present += fs::exists(dir + name);
    }
    if (present == count)
      found += (found.empty() ? "" : ",") + std::string(ext);
    else if (present > 0)
      found += std::string(found.empty() ? "" : ",") + "some " + ext;
  }
  return found;
}

// `evaluate STL -o DIR` empties DIR only when it is an evaluation's own folder.
TEST_F(Cli, EvaluateRefusesAFolderOfTheUsers) {
  writeStl(p("box.stl"), test::boxMesh({0, 0, 0}, {1, 1, 1}));
  fs::create_directory(p("notes"));
  writeBytes(p("notes/thesis.tex"), "months of work");
  expectOneLineError("evaluate " + p("box.stl") + " --solver geometric -o " + p("notes"), p("notes"),
                     "not a levelmorph evaluation folder");
  std::ifstream in(p("notes/thesis.tex"), std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "months of work");
  std::string out;
  EXPECT_EQ(test::runCli("evaluate " + p("box.stl") + " --solver geometric -q -o " + p("ev"), &out), 0) << out;
  EXPECT_EQ(test::runCli("evaluate " + p("box.stl") + " --solver geometric -q -o " + p("ev"), &out), 0) << out;
}

TEST_F(Cli, MorphFormatsChooseTheFrameFiles) {
  const std::string morph = "morph sphere:r=0.5 box:size=0.8 --res 24 --frames 3 -q ";
  std::string out;
  ASSERT_EQ(test::runCli(morph + "--formats stl -o " + p("s"), &out), 0) << out;
  EXPECT_EQ(frameFiles(p("s"), 3), "stl");
  EXPECT_FALSE(fs::exists(p("s/morph.pvd")));  // the collection lists .vtp files
  EXPECT_TRUE(fs::exists(p("s/summary.json")));
  EXPECT_EQ(out.find("morph.pvd"), std::string::npos) << out;

  ASSERT_EQ(test::runCli(morph + "--formats vtp,vdb -o " + p("v"), &out), 0) << out;
  EXPECT_EQ(frameFiles(p("v"), 3), "vtp,vdb");
  EXPECT_TRUE(fs::exists(p("v/morph.pvd")));

  // --vdb adds to the list; the default list is stl,vtp.
  ASSERT_EQ(test::runCli(morph + "--formats stl --vdb -o " + p("a"), &out), 0) << out;
  EXPECT_EQ(frameFiles(p("a"), 3), "stl,vdb");
  ASSERT_EQ(test::runCli(morph + "-o " + p("d"), &out), 0) << out;
  EXPECT_EQ(frameFiles(p("d"), 3), "stl,vtp");
}

TEST_F(Cli, MorphRejectsAnUnknownFormatBeforeWorking) {
  const std::string morph = "morph sphere:r=0.5 box:size=0.8 --res 24 --frames 3 -q ";
  expectOneLineError(morph + "--formats stl,ply -o " + p("m"), "--formats", "'ply'");
  expectOneLineError(morph + "--formats STL -o " + p("m"), "--formats", "'STL'");
  expectOneLineError(morph + "--formats stl, -o " + p("m"), "--formats", "empty entry");
  EXPECT_FALSE(fs::exists(p("m")));
  EXPECT_FALSE(fs::exists(p("m.partial")));
}

TEST_F(Cli, MorphOfDisjointShapesSaysHowToPlaceThem) {
  expectOneLineError("morph sphere:r=0.2 sphere:r=0.2,at=1,0,0 --res 30 -q -o " + p("m"), "morph", "--place-target");
  EXPECT_FALSE(fs::exists(p("m")));
  EXPECT_FALSE(fs::exists(p("m.partial")));
  // With the suggested placement it runs.
  std::string out;
  EXPECT_EQ(
      test::runCli("morph sphere:r=0.2 sphere:r=0.2,at=1,0,0 --place-target -1,0,0 --res 30 --frames 3 -q -o " + p("m"),
                   &out),
      0)
      << out;
}

}  // namespace
}  // namespace lm
