// The scripting API layer on its own (include/levelmorph/api.h, src/api/), without an interpreter: the
// field tables of frame records and mesh info, option names by alias, and the core's fields as the
// scripts name them.
// The bindings' own tests (tests/lua, python/tests) run the same functions through Lua and Python.
#include "levelmorph/api.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>

#include "levelmorph/error.h"
#include "test_support.h"

namespace lm::api {
namespace {

// Every documented field reads what it writes, in its own type (integers truncated, booleans 0/1).
TEST(ApiFrameFields, EveryFieldReadsWhatItWrites) {
  std::set<std::string> names;
  FrameRecord r;
  double v = 1.5;
  for (const FieldDoc& f : frameFields()) {
    EXPECT_TRUE(names.insert(std::string(f.name)).second) << f.name << " twice";
    setFrameValue(r, f.name, v);
    const double want = f.type == FieldType::Number ? v : (f.type == FieldType::Boolean ? 1.0 : double(int64_t(v)));
    EXPECT_EQ(frameValue(r, f.name), want) << f.name;
    v += 1;
  }
  EXPECT_EQ(names, (std::set<std::string>{"index", "time", "volume", "area", "genus", "watertight", "similarity",
                                          "symmetric_difference", "max_distance"}));
  EXPECT_EQ(r.index, 1);
  EXPECT_EQ(r.maxDistanceVoxels, 9.5);
  setFrameValue(r, "watertight", 0);
  EXPECT_FALSE(r.watertight);
}

TEST(ApiFrameFields, UnknownFieldIsAnErrorNamingIt) {
  FrameRecord r;
  try {
    setFrameValue(r, "colour", 1);
    FAIL() << "set an unknown field";
  } catch (const Error& e) {
    EXPECT_EQ(e.source(), "frame record");
    EXPECT_NE(e.problem().find("'colour'"), std::string::npos);
  }
  EXPECT_THROW(frameValue(r, "colour"), Error);
  // The reference documents every field the table has.
  const std::string md = referenceMarkdown();
  for (const FieldDoc& f : frameFields()) EXPECT_NE(md.find("| `" + std::string(f.name) + "` |"), std::string::npos);
}

// Mesh info is read-only: every documented field reads the statistic it names.
TEST(ApiMeshInfoFields, EveryFieldReadsItsStatistic) {
  MeshStats s;
  s.vertices = 8;
  s.triangles = 12;
  s.volume = 1;
  s.area = 6;
  s.shells = 1;
  s.eulerCharacteristic = 2;
  std::set<std::string> names;
  for (const FieldDoc& f : meshInfoFields()) names.insert(std::string(f.name));
  EXPECT_EQ(names.size(), meshInfoFields().size());
  EXPECT_EQ(meshInfoValue(s, "vertices"), 8);
  EXPECT_EQ(meshInfoValue(s, "triangles"), 12);
  EXPECT_EQ(meshInfoValue(s, "area"), 6);
  EXPECT_EQ(meshInfoValue(s, "euler_characteristic"), 2);
  EXPECT_EQ(meshInfoValue(s, "watertight"), 1);
  s.boundaryEdges = 3;
  EXPECT_EQ(meshInfoValue(s, "watertight"), 0);
  EXPECT_EQ(meshInfoValue(s, "boundary_edges"), 3);
  EXPECT_EQ(meshInfoValue(s, "oriented"), 1);
  for (const FieldDoc& f : meshInfoFields()) EXPECT_NO_THROW(meshInfoValue(s, f.name)) << f.name;
  try {
    meshInfoValue(s, "colour");
    FAIL() << "read an unknown field";
  } catch (const Error& e) {
    EXPECT_EQ(e.source(), "mesh info");
  }
}

// An alias takes the options of the operation it stands for, and its messages name the alias.
TEST(ApiAliases, AliasesTakeTheirOperationsOptions) {
  const Options ok{{"res", 8.0}};
  EXPECT_NO_THROW(checkOptions("voxelize", ok));
  EXPECT_NO_THROW(checkOptions("voxelise", ok));
  EXPECT_NO_THROW(checkOptions("optimise", Options{{"output", std::string("run")}}));
  try {
    checkOptions("voxelise", Options{{"resolution", 8.0}});
    FAIL() << "took an unknown option";
  } catch (const Error& e) {
    EXPECT_EQ(e.source(), "voxelise");
    EXPECT_NE(e.problem().find("it takes res, voxel, band"), std::string::npos) << e.problem();
  }
  std::set<std::string> module;
  for (const Operation& op : operations())
    if (op.scope == Scope::Module) module.insert(std::string(op.name));
  for (const char* n : {"voxelize", "voxelise", "optimize", "optimise"}) EXPECT_TRUE(module.count(n)) << n;
}

TEST(ApiFieldNames, CoreFieldsAreSpelledAsTheScriptsSetThem) {
  EXPECT_EQ(optionOfField("resolution"), "res");
  EXPECT_EQ(optionOfField("frames"), "frames");
  EXPECT_EQ(optionOfField("run_dir"), "output");
  EXPECT_EQ(optionOfField("part.stl"), "");
  EXPECT_EQ(scriptMessage(Error("resolution", "too fine"), " ="), "res =: too fine");
  EXPECT_EQ(scriptMessage(Error("frames", "need at least 3"), "="), "frames=: need at least 3");
  EXPECT_EQ(scriptMessage(Error("part.stl", "cannot read"), "="), "part.stl: cannot read");
}

// An evaluation given no work folder runs in a temporary one and removes it afterwards (before, every
// scripted evaluate() left a levelmorph-eval-* folder in /tmp); one given a folder keeps it.
TEST(ApiEvaluateShape, TemporaryWorkFolderIsRemovedAndAGivenOneKept) {
  namespace fs = std::filesystem;
  const TriMesh tet = test::boxMesh({0, 0, 0}, {1, 1, 1});
  std::string seen;
  FunctionEvaluator ev("probe", {"files"}, [&](const std::string& stl, const std::string& dir) {
    seen = dir;
    EXPECT_TRUE(fs::exists(stl)) << stl;
    return std::map<std::string, double>{{"files", double(std::distance(fs::directory_iterator(dir), {}))}};
  });
  const Evaluation temp = evaluateShape(ev, &tet, "", "", 0);
  ASSERT_TRUE(temp.ok()) << temp.reason;
  EXPECT_EQ(temp.objectives.at("files"), 1);  // the shape's STL was there while it ran
  EXPECT_EQ(temp.workDir, "");
  EXPECT_FALSE(seen.empty());
  EXPECT_FALSE(fs::exists(seen)) << seen;

  const fs::path kept = fs::path(test::tempDir("api-eval")) / "kept";
  const Evaluation given = evaluateShape(ev, &tet, "", kept.string(), 0);
  ASSERT_TRUE(given.ok()) << given.reason;
  EXPECT_EQ(given.workDir, kept.string());
  EXPECT_TRUE(fs::exists(kept / "shape.stl"));
}

}  // namespace
}  // namespace lm::api
