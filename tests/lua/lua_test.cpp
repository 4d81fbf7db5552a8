// Lua scripting: the operations table against the bindings and the docs, error positions, each operation,
// and the example scripts (which assert on their own results; these tests assert on what they return).
#include "levelmorph/lua.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "levelmorph/api.h"
#include "levelmorph/error.h"
#include "test_support.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kRoot = std::string(LM_TEST_DATA) + "/../..";

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs `code`; expects an lm::Error and returns it.
lm::Error scriptFails(const std::string& code, const std::string& name = "t.lua") {
  try {
    lm::lua::runString(code, name);
  } catch (const lm::Error& e) {
    return e;
  }
  ADD_FAILURE() << "script did not fail:\n" << code;
  return lm::Error("", "");
}

}  // namespace

TEST(LuaApi, EveryOperationIsBoundAndNothingElse) {
  const auto reg = lm::lua::registeredNames();
  const std::set<std::string> have(reg.begin(), reg.end());
  std::set<std::string> listed;
  for (const auto& op : lm::api::operations()) {
    if (op.pythonOnly) continue;
    const std::string n = op.scope == lm::api::Scope::Module
                              ? std::string(op.name)
                              : std::string(lm::api::scopeName(op.scope)) + "." + std::string(op.name);
    listed.insert(n);
    EXPECT_TRUE(have.count(n)) << n << " is in the operations table but not bound in Lua";
  }
  for (const auto& n : reg) {
    if (n.find(".__") != std::string::npos) continue;  // metamethods: the operators table
    EXPECT_TRUE(listed.count(n)) << n << " is bound in Lua but missing from the operations table (api.cpp)";
  }
  for (const char* m : {"Solid.__add", "Solid.__bor", "Solid.__mul", "Solid.__band", "Solid.__sub"})
    EXPECT_TRUE(have.count(m)) << m;
}

// The core names the lattice's field ("resolution"); the script reads the option it set, as Lua writes it.
TEST(LuaApi, CoreErrorsNameTheOptionAsLuaWritesIt) {
  const std::string m = scriptFails("lm.voxelize(lm.sphere(0.5), {res = 1048576})").what();
  EXPECT_NE(m.find("res =: "), std::string::npos) << m;
  EXPECT_NE(m.find("GiB"), std::string::npos) << m;
  EXPECT_EQ(m.find("resolution:"), std::string::npos) << m;
}

// The lattice anchor, as the CLI's --anchor: the grid holds the anchor as a sample, so its origin lies a
// whole number of voxels from it (exact up to the rounding of origin = anchor + h k); a wrong point is
// an error naming the option.
TEST(LuaApi, VoxelizeTakesTheLatticeAnchor) {
  const json r = lm::lua::runString(R"(
    local g = lm.voxelize(lm.sphere(0.5), {voxel = 0.1, anchor = {0.03, -0.02, 0.01}})
    local o = g:origin()
    local _, e = pcall(lm.voxelize, lm.sphere(0.5), {voxel = 0.1, anchor = {0.03, 0.01}})
    return {x = o[1], y = o[2], z = o[3], e = e}
  )",
                                    "anchor.lua");
  const double a[3] = {0.03, -0.02, 0.01};
  for (int i = 0; i < 3; ++i) {
    const double k = (r[std::string(1, "xyz"[i])].get<double>() - a[i]) / 0.1;
    EXPECT_NEAR(k, std::round(k), 1e-9) << "xyz"[i];
  }
  EXPECT_NE(r["e"].get<std::string>().find("voxelize: option 'anchor' must be a point"), std::string::npos) << r["e"];
}

// voxelize and optimize are spelled as the CLI and C++ spell them; the British spellings earlier scripts
// use are the same operations, and each names itself in its messages.
TEST(LuaApi, BritishSpellingsAreAliases) {
  const json r = lm::lua::runString(R"(
    local a = lm.voxelize(lm.sphere(0.5), {res = 16})
    local b = lm.voxelise(lm.sphere(0.5), {res = 16})
    local _, e1 = pcall(lm.voxelize, lm.sphere(0.5), {resolution = 16})
    local _, e2 = pcall(lm.optimize, {lm.sphere(0.5), lm.cube(0.8)}, lm.geometric({"volume"}), {frames = 4})
    local _, e3 = pcall(lm.optimise, {lm.sphere(0.5), lm.cube(0.8)}, lm.geometric({"volume"}), {frames = 4})
    return {a = a:leaf_count(), b = b:leaf_count(), da = a:voxel_size(), db = b:voxel_size(), e1 = e1, e2 = e2, e3 = e3}
  )",
                                    "alias.lua");
  EXPECT_GT(r["a"].get<int>(), 0);
  EXPECT_EQ(r["a"], r["b"]);
  EXPECT_EQ(r["da"], r["db"]);
  EXPECT_NE(r["e1"].get<std::string>().find("voxelize: unknown option 'resolution'"), std::string::npos) << r["e1"];
  EXPECT_NE(r["e2"].get<std::string>().find("optimize: option 'output'"), std::string::npos) << r["e2"];
  EXPECT_NE(r["e3"].get<std::string>().find("optimise: option 'output'"), std::string::npos) << r["e3"];
}

TEST(LuaApi, ScriptingDocHoldsTheGeneratedReference) {
  const std::string path = kRoot + "/docs/SCRIPTING.md";
  std::string doc = readText(path);
  const std::string begin = "<!-- api:begin (generated from src/lua/api.cpp; LM_UPDATE_DOCS=1 rewrites it) -->\n";
  const std::string end = "<!-- api:end -->";
  const size_t b = doc.find(begin), e = doc.find(end);
  ASSERT_NE(b, std::string::npos) << path << " lacks the begin marker";
  ASSERT_NE(e, std::string::npos) << path << " lacks the end marker";
  const std::string want = lm::api::referenceMarkdown();
  const std::string got = doc.substr(b + begin.size(), e - b - begin.size());
  if (got != want && std::getenv("LM_UPDATE_DOCS")) {
    doc.replace(b + begin.size(), e - b - begin.size(), want);
    std::ofstream(path, std::ios::binary) << doc;
    GTEST_SKIP() << "rewrote " << path;
  }
  EXPECT_EQ(got, want) << "docs/SCRIPTING.md is out of date; rerun this test with LM_UPDATE_DOCS=1";
}

TEST(LuaErrors, BadArgumentTypeNamesScriptLine) {
  const lm::Error e = scriptFails("local lm = require('levelmorph')\n\nlocal s = lm.sphere('big')\n", "bad.lua");
  EXPECT_EQ(e.source(), "bad.lua:3");
  EXPECT_NE(e.problem().find("bad argument #1 to 'sphere' (number expected, got string)"), std::string::npos)
      << e.problem();
}

TEST(LuaErrors, LibraryErrorsNameScriptLine) {
  lm::Error e = scriptFails("local s = lm.sphere(-1)", "neg.lua");
  EXPECT_EQ(e.source(), "neg.lua:1");
  EXPECT_NE(e.problem().find("sphere"), std::string::npos) << e.problem();

  e = scriptFails("local a = lm.sphere(0.5)\nlocal r = lm.morph(a, lm.cube(0.8), {frame = 3})\n", "opt.lua");
  EXPECT_EQ(e.source(), "opt.lua:2");
  EXPECT_NE(e.problem().find("morph: unknown option 'frame'"), std::string::npos) << e.problem();
  EXPECT_NE(e.problem().find("frames"), std::string::npos) << "should list the options it takes: " << e.problem();

  e = scriptFails("local m = lm.mesh(lm.extract(lm.voxelise(lm.sphere(0.5), {res = 12})))\nprint(m:distance(0, 0, 0))",
                  "m.lua");
  EXPECT_EQ(e.source(), "m.lua:2");
  EXPECT_NE(e.problem().find("no closed-form distance"), std::string::npos) << e.problem();

  e = scriptFails("lm.read_mesh('/nonexistent/part.stl')", "io.lua");
  EXPECT_EQ(e.source(), "io.lua:1");
  EXPECT_NE(e.problem().find("/nonexistent/part.stl"), std::string::npos) << e.problem();

  e = scriptFails("local s = lm.sphere(0.5)\nlocal t = s.translate(1, 2, 3)", "self.lua");
  EXPECT_EQ(e.source(), "self.lua:2");
  EXPECT_NE(e.problem().find("calling 'translate' on bad self (Solid expected, got number)"), std::string::npos)
      << e.problem();

  e = scriptFails("local s = lm.sphere(0.5)\n\nlocal u = s + 3", "op.lua");
  EXPECT_EQ(e.source(), "op.lua:3");

  e = scriptFails("local x = 1\nlocal y = = 2\n", "syntax.lua");
  EXPECT_EQ(e.source(), "syntax.lua:2");

  e = scriptFails("error('plain failure')", "plain.lua");
  EXPECT_EQ(e.source(), "plain.lua:1");
  EXPECT_EQ(e.problem(), "plain failure");
}

TEST(LuaErrors, BrokenScriptFileReportsItsLine) {
  const std::string dir = lm::test::tempDir("lua_broken");
  const std::string path = dir + "/broken.lua";
  std::ofstream(path)
      << "-- a script with a mistake on line 4\nlocal lm = require('levelmorph')\nlocal a = lm.sphere(0.5)\n"
         "local g = lm.voxelise(a, {res = 'fine'})\n";
  try {
    lm::lua::runFile(path);
    FAIL() << "no error";
  } catch (const lm::Error& e) {
    EXPECT_EQ(e.source(), path + ":4");
    EXPECT_NE(e.problem().find("'res' must be a number"), std::string::npos) << e.problem();
  }
  std::string out;
  EXPECT_EQ(lm::test::runCli("run " + path, &out), 1) << out;
  EXPECT_NE(out.find("levelmorph: " + path + ":4: voxelise: option 'res' must be a number"), std::string::npos) << out;
  EXPECT_EQ(lm::test::runCli("run " + dir + "/missing.lua", &out), 1) << out;
  EXPECT_NE(out.find("missing.lua: cannot read the script"), std::string::npos) << out;
}

TEST(LuaErrors, ScriptsCatchErrorsWithPcall) {
  const json r = lm::lua::runString(
      "local ok, err = pcall(lm.sphere, 'x')\n"
      "local ok2, err2 = pcall(function() return lm.cube(1) * 'y' end)\n"
      "return {ok = ok, err = err, ok2 = ok2, after = lm.sphere(1):describe()}");
  EXPECT_EQ(r["ok"], false);
  EXPECT_NE(r["err"].get<std::string>().find("number expected"), std::string::npos) << r.dump();
  EXPECT_EQ(r["ok2"], false);
  EXPECT_EQ(r["after"], "sphere:r=1");
}

TEST(LuaErrors, ScriptsCannotReachTheFinalisers) {
  const json r = lm::lua::runString(
      "local g = lm.voxelise(lm.sphere(1), {res = 8})\n"
      "local ok = pcall(function() getmetatable(g).__gc(g) end)\n"
      "local ok2 = pcall(setmetatable, g, {})\n"
      "collectgarbage()\n"
      "return {meta = getmetatable(g), ok = ok, ok2 = ok2, leaves = g:leaf_count()}");
  EXPECT_EQ(r["meta"], "lm.Grid");
  EXPECT_EQ(r["ok"], false);
  EXPECT_EQ(r["ok2"], false);
  EXPECT_GT(r["leaves"].get<int>(), 0);
}

TEST(LuaRun, ArgumentsAndReturnValue) {
  const json r = lm::lua::runString(
      "local a, b = ...\nreturn {n = #arg, first = arg[1], second = b, script = arg[0], list = {1, 2.5, 'x'}}",
      "args.lua", {"out/dir", "--res"});
  EXPECT_EQ(r["n"], 2);
  EXPECT_EQ(r["first"], "out/dir");
  EXPECT_EQ(r["second"], "--res");
  EXPECT_EQ(r["script"], "args.lua");
  EXPECT_EQ(r["list"], json({1, 2.5, "x"}));
}

TEST(LuaRun, CliPassesArguments) {
  const std::string dir = lm::test::tempDir("lua_cli");
  const std::string path = dir + "/hello.lua";
  std::ofstream(path) << "print('args', #arg, arg[1], arg[2], lm.sphere(0.25):describe())\n";
  std::string out;
  EXPECT_EQ(lm::test::runCli("run " + path + " one --two", &out), 0) << out;
  EXPECT_NE(out.find("args\t2\tone\t--two\tsphere:r=0.25"), std::string::npos) << out;
}

TEST(LuaSolids, PrimitivesOperatorsTransforms) {
  const json r = lm::lua::runString(R"(
    local s, c = lm.sphere(0.5), lm.cube(0.8)
    local lo, hi = c:translate(1, 0, 0):bounds()
    return {
      union = (s + c):describe(), bor = (s | c):describe(), inter = (s * c):describe(), band = (s & c):describe(),
      diff = (s - c):describe(), fn_union = lm.union(s, c):describe(),
      d_out = s:distance(1, 0, 0), d_in = s:distance(0, 0, 0),
      d_moved = s:translate(1, 0, 0):distance(1, 0, 0), d_scaled = s:scale(2):distance(1, 0, 0),
      d_rot = lm.box(1, 0.2, 0.2):rotate(0, 0, 90):distance(0, 0.5, 0),
      lo = lo, hi = hi, analytic = s:analytic(),
      spec = lm.spec("cylinder:r=0.3,h=1"):describe(), solid = lm.solid("torus:R=0.4,r=0.1"):describe(),
      kinds = {lm.cylinder(0.3, 1):describe(), lm.cone(0.5, 1):describe(), lm.torus(0.4, 0.1):describe(),
               lm.prism(0.5, 1):describe(), lm.capsule(0.2, 0.6):describe(), lm.box(0.8):describe()},
      tostr = tostring(s),
    })");
  EXPECT_NE(r["union"].get<std::string>().find("union("), std::string::npos) << r.dump();
  EXPECT_EQ(r["union"], r["bor"]);
  EXPECT_EQ(r["union"], r["fn_union"]);
  EXPECT_NE(r["inter"].get<std::string>().find("intersection("), std::string::npos) << r.dump();
  EXPECT_EQ(r["inter"], r["band"]);
  EXPECT_NE(r["diff"].get<std::string>().find("difference("), std::string::npos) << r.dump();
  EXPECT_NEAR(r["d_out"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(r["d_in"].get<double>(), -0.5, 1e-12);
  EXPECT_NEAR(r["d_moved"].get<double>(), -0.5, 1e-12);
  EXPECT_NEAR(r["d_scaled"].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(r["d_rot"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(r["lo"][0].get<double>(), 0.6, 1e-12);
  EXPECT_NEAR(r["hi"][0].get<double>(), 1.4, 1e-12);
  EXPECT_EQ(r["analytic"], true);
  EXPECT_EQ(r["spec"], "cylinder:r=0.3,h=1");
  EXPECT_EQ(r["kinds"].size(), 6u);
  EXPECT_EQ(r["tostr"], "sphere:r=0.5");
}

TEST(LuaGrids, VoxeliseExtractWriteRead) {
  const std::string dir = lm::test::tempDir("lua_grid");
  const json r = lm::lua::runString(R"(
    local dir = ...
    local g = lm.voxelise(lm.sphere(0.5), {res = 24, band = 3})
    local i, j, k = g:dims()
    g:write(dir .. "/s.vdb"); g:write(dir .. "/s.vti")
    local back = lm.read_grid(dir .. "/s.vdb")
    local ri = lm.reinitialise(g)
    local m = lm.extract(g)
    m:write(dir .. "/s.stl"); m:write(dir .. "/s.obj"); m:write(dir .. "/s.vtp")
    local again = lm.read_mesh(dir .. "/s.stl")
    local info = m:info()
    local ok_fmt = pcall(function() m:write(dir .. "/s.xyz") end)
    local ev = lm.voxelise(m, {voxel = g:voxel_size()})
    return {h = g:voxel_size(), dims = {i, j, k}, leaves = g:leaf_count(), band = g:band(), mem = g:memory_bytes(),
            centre = g:value(0, 0, 0), surface = g:value(0.5, 0, 0), back_leaves = back:leaf_count(),
            ri_leaves = ri:leaf_count(), tris = m:triangle_count(), verts = m:vertex_count(),
            again = again:triangle_count(), info = info, ok_fmt = ok_fmt, mesh_leaves = ev:leaf_count(),
            origin = g:origin()}
  )",
                                    "grid.lua", {dir});
  EXPECT_GT(r["h"].get<double>(), 0);
  EXPECT_EQ(r["dims"].size(), 3u);
  EXPECT_GT(r["leaves"].get<int>(), 0);
  EXPECT_EQ(r["band"], 3);
  EXPECT_LT(r["centre"].get<double>(), 0);
  EXPECT_NEAR(r["surface"].get<double>(), 0, 0.5 * r["h"].get<double>());
  EXPECT_EQ(r["back_leaves"], r["leaves"]);
  EXPECT_GT(r["ri_leaves"].get<int>(), 0);
  EXPECT_GT(r["tris"].get<int>(), 100);
  EXPECT_EQ(r["again"], r["tris"]);
  EXPECT_EQ(r["info"]["watertight"], true);
  EXPECT_EQ(r["info"]["genus"], 0);
  EXPECT_EQ(r["info"]["shells"], 1);
  EXPECT_NEAR(r["info"]["volume"].get<double>(), 4.0 / 3 * M_PI * 0.125, 0.05 * 4.0 / 3 * M_PI * 0.125);
  for (const auto& f : lm::api::meshInfoFields()) EXPECT_TRUE(r["info"].contains(std::string(f.name))) << f.name;
  EXPECT_EQ(r["ok_fmt"], false);
  EXPECT_GT(r["mesh_leaves"].get<int>(), 0);
  for (const char* f : {"s.vdb", "s.vti", "s.stl", "s.obj", "s.vtp"}) EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
}

TEST(LuaMorph, InMemoryRecordsMeshesAndFrameFiles) {
  const std::string dir = lm::test::tempDir("lua_morph");
  const json r = lm::lua::runString(R"(
    local dir = ...
    local f = lm.morph(lm.sphere(0.5), "box:size=0.8", {frames = 4, res = 20, meshes = true})
    lm.write_frames(f, dir .. "/f.csv"); lm.write_frames(f, dir .. "/f.json")
    local t = lm.morph(lm.sphere(0.5), lm.cube(0.8), {res = 20, times = {0, 0.05, 0.1}})
    return {n = #f, converged = f.converged, voxel = f.voxel_size, steps = f.steps, note = f.note,
            final_time = f.final_time, first = f[1], last = f[#f], tris = f[#f].mesh:triangle_count(),
            times = #t, whole = f}
  )",
                                    "morph.lua", {dir});
  EXPECT_EQ(r["n"], 4);
  EXPECT_EQ(r["converged"], true);
  EXPECT_GT(r["voxel"].get<double>(), 0);
  EXPECT_EQ(r["steps"], 0);
  EXPECT_EQ(r["times"], 3);
  for (const auto& f : lm::api::frameFields()) EXPECT_TRUE(r["last"].contains(std::string(f.name))) << f.name;
  for (const auto& f : lm::api::morphFields()) EXPECT_TRUE(r["whole"].contains(std::string(f.name))) << f.name;
  EXPECT_TRUE(r["whole"].contains("4"));
  EXPECT_EQ(r["first"]["index"], 0);
  EXPECT_EQ(r["last"]["index"], 3);
  EXPECT_EQ(r["last"]["genus"], 0);
  EXPECT_GT(r["tris"].get<int>(), 0);
  const std::string csv = readText(dir + "/f.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "index,time,volume,area,genus,watertight,similarity,symmetric_difference,max_distance");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  const json j = json::parse(readText(dir + "/f.json"));
  ASSERT_EQ(j.size(), 4u);
  EXPECT_EQ(j[3]["volume"].get<double>(), r["last"]["volume"].get<double>());
}

TEST(LuaObjective, FunctionsAsEvaluators) {
  const json r = lm::lua::runString(R"(
    local vol = lm.objective(function(stl, dir) return {volume = lm.read_mesh(stl):info().volume, dir_len = #dir} end,
                             {"volume"}, "lua:volume")
    local m = lm.extract(lm.voxelise(lm.sphere(0.5), {res = 20}))
    local good = lm.evaluate(vol, m)
    local broken = lm.evaluate(lm.objective(function() error("solver diverged") end, "cd"), m)
    local missing = lm.evaluate(lm.objective(function() return {lift = 1} end, {"cd"}), m)
    return {good = good, broken = broken, missing = missing, name = vol:name(), names = vol:objective_names(),
            volume = m:info().volume}
  )",
                                    "obj.lua");
  EXPECT_EQ(r["good"]["ok"], true) << r.dump();
  EXPECT_NEAR(r["good"]["objectives"]["volume"].get<double>(), r["volume"].get<double>(), 1e-6);
  EXPECT_FALSE(r["good"]["objectives"].contains("dir_len"));
  EXPECT_EQ(r["broken"]["ok"], false);
  EXPECT_NE(r["broken"]["reason"].get<std::string>().find("solver diverged"), std::string::npos) << r.dump();
  EXPECT_EQ(r["missing"]["ok"], false);
  EXPECT_NE(r["missing"]["reason"].get<std::string>().find("cd"), std::string::npos);
  EXPECT_EQ(r["name"], "lua:volume");
  EXPECT_EQ(r["names"], json({"volume"}));
}

TEST(LuaExamples, SphereToCube) {
  const std::string dir = lm::test::tempDir("lua_s2c") + "/out";
  const json r = lm::lua::runFile(kRoot + "/examples/lua/sphere_to_cube.lua", {dir, "48", "9"});
  EXPECT_EQ(r["frames"], 9);
  EXPECT_EQ(r["genus"], 0);
  EXPECT_TRUE(r.contains("converged"));
  EXPECT_NEAR(r["first_volume"].get<double>(), 4.0 / 3 * M_PI * 0.125, 0.03 * 0.5236);
  EXPECT_NEAR(r["last_volume"].get<double>(), 0.512, 0.03 * 0.512);
  EXPECT_TRUE(fs::exists(dir + "/frames/frame_008.stl"));
  EXPECT_TRUE(fs::exists(dir + "/morph.pvd"));
  EXPECT_TRUE(fs::exists(dir + "/frames.csv"));
}

TEST(LuaExamples, TriadOfMorphPaths) {
  const std::string dir = lm::test::tempDir("lua_triad");
  const json r = lm::lua::runFile(kRoot + "/examples/lua/triad.lua", {dir, "40", "6"});
  ASSERT_EQ(r["paths"].size(), 3u) << r.dump();
  const char* names[] = {"cylinder_to_cone", "cone_to_cube", "cube_to_cylinder"};
  const double vols[] = {M_PI * 0.16, M_PI * 0.25 / 3, 0.512};
  for (int i = 0; i < 3; ++i) {
    const json& p = r["paths"][i];
    EXPECT_EQ(p["path"], names[i]);
    EXPECT_EQ(p["frames"], 6);
    EXPECT_EQ(p["genus"], 0);
    EXPECT_NEAR(p["first_volume"].get<double>(), vols[i], 0.05 * vols[i]);
    EXPECT_NEAR(p["last_volume"].get<double>(), vols[(i + 1) % 3], 0.05 * vols[(i + 1) % 3]);
    EXPECT_TRUE(fs::exists(dir + "/" + names[i] + "/summary.json")) << names[i];
  }
}

// The seed's region cases as scripts. The exit shapes and the pins keep their cross-section area, so the
// domain's volume may move only by the lattice's rendering of the new edges: 0.5 % at these resolutions.
TEST(LuaExamples, CoolingHoleExitsSquareAndTriangle) {
  for (const char* exit : {"square", "triangle"}) {
    SCOPED_TRACE(exit);
    const std::string dir = lm::test::tempDir(std::string("lua_cooling_") + exit);
    const json r = lm::lua::runFile(kRoot + "/examples/lua/cooling_hole.lua", {dir, exit, "100", "4"});
    EXPECT_TRUE(r["converged"].get<bool>());
    EXPECT_EQ(r["frames"], 4);
    const double v0 = r["first_volume"], v1 = r["last_volume"];
    EXPECT_NEAR(v1, v0, 0.005 * v0);
    EXPECT_TRUE(fs::exists(dir + "/frames/frame_003.stl"));
  }
}

TEST(LuaExamples, PinFinsInAFixedPassage) {
  const std::string dir = lm::test::tempDir("lua_pin_fins");
  const json r = lm::lua::runFile(kRoot + "/examples/lua/pin_fins.lua", {dir, "120", "4"});
  EXPECT_TRUE(r["converged"].get<bool>());
  const double v0 = r["first_volume"], v1 = r["last_volume"];
  EXPECT_NEAR(v1, v0, 0.005 * v0);
}

TEST(LuaOptimise, LuaObjectiveFromWorkerThreadsAndBuiltIns) {
  const std::string dir = lm::test::tempDir("lua_opt");
  const json r = lm::lua::runString(R"(
    local dir = ...
    local parents = {lm.cylinder(0.4, 1.0), lm.cone(0.5, 1.0), "box:size=0.8"}
    local calls = 0
    local vol = lm.objective(function(stl) calls = calls + 1; return {volume = lm.read_mesh(stl):info().volume} end, "volume")
    local a = lm.optimise(parents, vol, {output = dir .. "/a", frames = 4, res = 20, max_generations = 2, explore = 0, workers = 2})
    local g = lm.optimise(parents, lm.geometric({"volume", "area"}),
                          {output = dir .. "/g", objectives = "volume:max,area", frames = 4, res = 20, max_generations = 1, explore = 0})
    local again = lm.optimise(parents, vol, {output = dir .. "/a", frames = 4, res = 20, max_generations = 2, explore = 0})
    local ok, err = pcall(lm.optimise, parents, vol, {output = dir .. "/b", objectives = "volume:up"})
    return {a = a, g = g, calls = calls, again = again, err = err,
            geo = lm.geometric():objective_names(), cmd = lm.command("echo volume=1", "volume"):name()}
  )",
                                    "opt.lua", {dir});
  const json& a = r["a"];
  for (const auto& f : lm::api::optimiseFields()) EXPECT_TRUE(a.contains(std::string(f.name))) << f.name;
  EXPECT_GT(a["evaluations"].get<int>(), 0);
  EXPECT_EQ(r["calls"], a["evaluations"]);
  EXPECT_GE(a["generations"].get<int>(), 1);
  EXPECT_TRUE(fs::exists(a["best_stl"].get<std::string>()));
  EXPECT_NEAR(a["best_objectives"]["volume"].get<double>(), a["best"].get<double>(), 1e-12);
  // minimising volume: the best is at most the cone's volume (the smallest parent)
  EXPECT_LT(a["best"].get<double>(), M_PI * 0.25 / 3 * 1.05);
  EXPECT_FALSE(r["g"]["pareto"].empty());
  EXPECT_EQ(r["again"]["evaluations"], 0) << "a resumed run re-uses the store";
  EXPECT_EQ(r["again"]["best_id"], a["best_id"]);
  EXPECT_NE(r["err"].get<std::string>().find("NAME:min or NAME:max"), std::string::npos) << r["err"];
  EXPECT_EQ(r["geo"], json({"volume"}));
  EXPECT_EQ(r["cmd"], "command:echo volume=1");
}

TEST(LuaExamples, Optimise) {
  const std::string dir = lm::test::tempDir("lua_optex") + "/run";
  const json r = lm::lua::runFile(kRoot + "/examples/lua/optimise.lua", {dir, "32", "5"});
  EXPECT_GE(r["best"].get<double>(), r["best_parent"].get<double>() - 0.01);
  EXPECT_GE(r["generations"].get<int>(), 2);
  EXPECT_TRUE(fs::exists(r["best_stl"].get<std::string>()));
}

// Issue 15: the drag case's stop and warm settings as options (a non-default averaging window shows in the
// name; the floors do not), the film-cooling case refusing the drag-only ones, and evaluate's start_from
// (the geometric objective takes no hint: it starts cold, started_from empty).
TEST(LuaDrag, StopAndWarmOptionsAndStartFrom) {
  const json r = lm::lua::runString(R"(
    local drag = lm.openfoam("drag", {stop_when_converged = false, min_iterations = 200, warm_min_iterations = 90,
                                      warm_start = false, average = 50})
    local vol = lm.geometric("volume")
    local e = lm.evaluate(vol, lm.extract(lm.voxelise(lm.box(1, 1, 1), {res = 16})), {start_from = "/nonexistent/earlier"})
    return {name = drag:name(), ok = e.ok, from = e.started_from})");
  EXPECT_EQ(
      r["name"],
      "openfoam:drag:re=10000:kOmegaSST:mesh=2/3/2/3:domain=3.5/7.5/2.5:it=400:layer_check=relaxed:simplec:avg=50");
  EXPECT_EQ(r["ok"], true);
  EXPECT_EQ(r["from"], "");
  EXPECT_NE(
      std::string(scriptFails("lm.openfoam('film-cooling', {stop_when_converged = false})").what()).find("drag case"),
      std::string::npos);
  // The film-cooling case takes warm starts too: the options are accepted and checked (they are not in the
  // evaluator's name, so this does not see their values; the smoke test runs a warm start).
  const json f = lm::lua::runString(R"(
    local fc = lm.openfoam("film-cooling", {warm_start = false, warm_min_iterations = 150})
    return {name = fc:name()})");
  EXPECT_EQ(f["name"].get<std::string>().rfind("openfoam:film-cooling:", 0), 0u);
  // The coupling is named in both cases (SIMPLEC by default, SIMPLE with simplec = false).
  EXPECT_NE(f["name"].get<std::string>().find(":simplec"), std::string::npos) << f["name"];
  for (const char* c : {"film-cooling", "drag"}) {
    const json def = lm::lua::runString(std::string("return {name = lm.openfoam('") + c + "'):name()}");
    EXPECT_NE(def["name"].get<std::string>().find(":simplec"), std::string::npos) << def["name"];
    const json simple =
        lm::lua::runString(std::string("return {name = lm.openfoam('") + c + "', {simplec = false}):name()}");
    EXPECT_EQ(simple["name"].get<std::string>().find(":simplec"), std::string::npos) << simple["name"];
  }
  EXPECT_NE(std::string(scriptFails("lm.openfoam('drag', {simplec = 1})").what()).find("simplec"), std::string::npos);
  // Averaging over placements of the flow mesh: named (it changes the number), drag only, checked.
  const json placed = lm::lua::runString("return {name = lm.openfoam('drag', {placements = 4}):name()}");
  EXPECT_EQ(placed["name"].get<std::string>().substr(placed["name"].get<std::string>().size() - 13), ":placements=4");
  EXPECT_NE(std::string(scriptFails("lm.openfoam('film-cooling', {placements = 2})").what()).find("drag case"),
            std::string::npos);
  EXPECT_NE(std::string(scriptFails("lm.openfoam('drag', {placements = 0})").what()).find("placements"),
            std::string::npos);
  EXPECT_NE(std::string(scriptFails("lm.openfoam('film-cooling', {warm_min_iterations = -1})").what())
                .find("warm_min_iterations"),
            std::string::npos);
  EXPECT_NE(std::string(scriptFails("lm.openfoam('drag', {min_iterations = -1})").what()).find("min_iterations"),
            std::string::npos);
}

TEST(LuaFilmCooling, ParentsRegionAndObjective) {
  // The parents have the round hole's area: inside the plate (0 >= y >= -t) each holds A L; the region is
  // everything above y = -t/2; the objective is the film-cooling case's.
  const json r = lm::lua::runString(R"(
    local D, t = 1e-3, 3.5e-3 * math.sin(math.rad(35))
    local plate = lm.box(0.05, t, 0.05):translate(0, -t / 2, 0)
    local v = {}
    for _, s in ipairs({"square", "circle", "triangle"}) do
      v[s] = lm.extract(lm.voxelise(lm.film_cooling_hole(s) * plate, {voxel = D / 32})):info().volume
    end
    local region = lm.film_cooling_region()
    local obj = lm.openfoam("film-cooling", {mesh = "tiny", blowing_ratio = 0.5})
    return {v = v, above = region:distance(0, -0.4 * t, 0), below = region:distance(0, -0.6 * t, 0),
            names = obj:objective_names(), name = obj:name()})");
  const double al = 0.25 * 3.14159265358979 * 1e-6 * 3.5e-3;
  for (const char* s : {"square", "circle", "triangle"})
    EXPECT_NEAR(r["v"][s].get<double>(), al, 0.01 * al) << s;  // 1%: the D/32 lattice, as the C++ test
  EXPECT_LT(r["above"].get<double>(), 0);
  EXPECT_GT(r["below"].get<double>(), 0);
  EXPECT_EQ(r["names"], json::array({"eta", "mdot"}));
  EXPECT_NE(r["name"].get<std::string>().find("film-cooling"), std::string::npos);
  EXPECT_NE(std::string(scriptFails("lm.film_cooling_hole('hexagon')").what()).find("hexagon"), std::string::npos);
  EXPECT_NE(std::string(scriptFails("lm.openfoam('film-cooling', {pitch = 1})").what()).find("option 'pitch'"),
            std::string::npos);
  EXPECT_NE(std::string(scriptFails("lm.openfoam('drag', {blowing_ratio = 1})").what()).find("film-cooling"),
            std::string::npos);
  EXPECT_NE(std::string(scriptFails("lm.openfoam('film-cooling', {colour = 1})").what()).find("unknown option"),
            std::string::npos);
}
