// What a script cannot do (issue 14, item 3): crash the program through the debug library (finalisers
// called twice, one type's metatable on another userdata, registry tampering), run precompiled bytecode,
// or, in the sandbox, reach io / os / debug / native modules / shell commands. Each attack runs in a
// child process (levelmorph run), so a crash is this test's failure, not the end of the test program.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include "levelmorph/error.h"
#include "levelmorph/lua.h"
#include "test_support.h"

namespace {

struct Outcome {
  int code;
  std::string output;
};

Outcome runScript(const std::string& name, const std::string& code, const std::string& flags = "") {
  const std::string dir = lm::test::tempDir("lua_safety");
  const std::string path = dir + "/" + name + ".lua";
  std::ofstream(path) << code;
  Outcome o;
  o.code = lm::test::runCli("run " + flags + (flags.empty() ? "" : " ") + path + " " + dir, &o.output);
  return o;
}

// The script must run to its end (it prints "survived") and exit 0: every trick is refused or harmless.
void expectSurvives(const std::string& name, const std::string& code, const std::string& flags = "") {
  SCOPED_TRACE(name);
  const Outcome o = runScript(name, code + "\nprint('survived')\n", flags);
  EXPECT_EQ(o.code, 0) << "exit " << o.code << " (>= 128: killed by signal " << o.code - 128 << ")\n" << o.output;
  EXPECT_NE(o.output.find("survived"), std::string::npos) << o.output;
}

// ---------- the debug library in the default mode ----------

TEST(LuaSafety, FinalisersCalledTwiceAreHarmless) {
  expectSurvives("gc_twice", R"lua(
    local s = lm.sphere(1)
    local mt = debug.getmetatable(s)
    mt.__gc(s); mt.__gc(s)
    local ok, err = pcall(s.describe, s)
    assert(not ok and err:find("finalised Solid"), err)
    mt.__gc(5); mt.__gc(); mt.__gc(io.stdout); mt.__gc({})
    for _, v in ipairs({lm.voxelise(lm.sphere(1), {res = 8}), lm.read_mesh and lm.extract(lm.voxelise(lm.sphere(1), {res = 8})),
                        lm.geometric("volume")}) do
      local m = debug.getmetatable(v)
      m.__gc(v); m.__gc(v)
      assert(not pcall(function() return tostring(v) .. v:name() end))
    end
    s = nil
    collectgarbage(); collectgarbage()  -- the collector finalises them once more: still nothing
  )lua");
}

// Lua's own io trusts a userdata's metatable as its type (luaL_checkudata): a Solid given a file
// handle's metatable was closed as a FILE* at collection. So debug.setmetatable leaves userdata alone,
// and our functions check a tag in the object's memory, never its metatable.
TEST(LuaSafety, OneTypesMetatableOnAnotherUserdataIsRefused) {
  expectSurvives("type_confusion", R"lua(
    local solidMeta = debug.getmetatable(lm.sphere(1))
    local g = lm.voxelise(lm.sphere(1), {res = 8})
    local ok, err = pcall(debug.setmetatable, g, solidMeta)
    assert(not ok and err:find("keeps its metatable"), err)
    assert(not pcall(debug.setmetatable, lm.sphere(1), debug.getmetatable(io.stdout)))
    assert(not pcall(debug.setmetatable, io.stdout, solidMeta))
    assert(debug.setmetatable(5, nil) == 5)  -- other values as Lua does
    -- The methods themselves, called on the wrong userdata or a table shaped like one:
    ok, err = pcall(solidMeta.__index.describe, g)
    assert(not ok and err:find("Solid expected, got Grid"), err)
    assert(not pcall(solidMeta.__index.translate, io.stdout, 1, 2, 3))
    assert(not pcall(solidMeta.__add, g, lm.sphere(1)))
    assert(not pcall(solidMeta.__tostring, setmetatable({}, solidMeta)))
    assert(not pcall(lm.voxelise, io.stdout))
    assert(not pcall(debug.getmetatable(io.stdout).__index.close, lm.sphere(1)))
    g = nil
    collectgarbage(); collectgarbage()
  )lua");
}

TEST(LuaSafety, RegistryTamperingIsRefused) {
  expectSurvives("registry", R"lua(
    local mesh = lm.extract(lm.voxelise(lm.sphere(0.5), {res = 8}))
    local o = lm.objective(function(stl, dir) return {v = 1} end, "v")
    local reg = debug.getregistry()
    for k, v in pairs(reg) do
      if type(v) == "thread" and v ~= coroutine.running() then reg[k] = nil end
      if type(v) == "function" and k ~= 2 then reg[k] = nil end
    end
    collectgarbage(); collectgarbage()
    local e = lm.evaluate(o, mesh)
    assert(not e.ok and e.reason:find("gone"), e.reason)
    assert(debug.setuservalue(lm.cube(1), {}) == nil)  -- our objects have no user values to replace
    reg["lm.Solid"] = 5   -- not a metatable any more
    local ok, err = pcall(lm.sphere, 1)
    assert(not ok and err:find("no metatable"), err)
  )lua");
}

TEST(LuaSafety, AnObjectiveFinalisedInsideItsOwnFunction) {
  expectSurvives("gc_inside", R"lua(
    local mesh = lm.extract(lm.voxelise(lm.sphere(0.5), {res = 8}))
    local o
    o = lm.objective(function(stl, dir)
      local m = debug.getmetatable(o)
      m.__gc(o)
      collectgarbage()
      return {v = 2}
    end, "v")
    local e = lm.evaluate(o, mesh)
    assert(e.ok and e.objectives.v == 2, e.reason)
    local ok, err = pcall(lm.evaluate, o, mesh)
    assert(not ok and err:find("finalised Objective"), err)
  )lua");
}

TEST(LuaSafety, HooksThatRaiseDoNotUnwindThroughCxx) {
  expectSurvives("hooks", R"lua(
    -- A call hook raising when lm.voxelise is called: before the C function runs, so no C++ frame.
    debug.sethook(function() if debug.getinfo(2, "f").func == lm.voxelise then error("hook") end end, "c")
    local ok = pcall(lm.voxelise, lm.sphere(1), {res = 8})
    debug.sethook()
    assert(not ok)
    debug.sethook(function() error("count") end, "", 1000)
    ok = pcall(function() local x = 0; for i = 1, 1e6 do x = x + i end end)
    debug.sethook()
    assert(not ok)
  )lua");
}

// ---------- bytecode ----------

TEST(LuaSafety, BinaryChunksAreRefusedEverywhere) {
  expectSurvives("bytecode", R"lua(
    local dir = ...
    local bin = string.dump(function() return 42 end)
    local broken = bin:sub(1, 20) .. string.rep("\255", #bin - 20)
    for _, chunk in ipairs({bin, broken}) do
      for _, mode in ipairs({nil, "b", "bt", "t"}) do
        local f, err = load(chunk, "x", mode)
        assert(f == nil and type(err) == "string", "load accepted a binary chunk")
      end
      local pieces = {chunk}
      assert(load(function() return table.remove(pieces) end) == nil)
    end
    local path = dir .. "/chunk.luac"
    local out = assert(io.open(path, "wb")); out:write(broken); out:close()
    assert(loadfile(path) == nil and loadfile(path, "b") == nil)
    assert(not pcall(dofile, path))
    local mod = assert(io.open(dir .. "/binmod.lua", "wb")); mod:write(broken); mod:close()
    package.path = dir .. "/?.lua"
    local ok, err = pcall(require, "binmod")
    assert(not ok and err:find("binary"), err)
    local txt = assert(io.open(dir .. "/textmod.lua", "w")); txt:write("return {v = 7}"); txt:close()
    assert(require("textmod").v == 7)
    assert(load("return 1 + 1")() == 2 and load("return ...", "c", "t", {})(5) == 5)
  )lua");
}

TEST(LuaSafety, ABinaryScriptFileIsAOneLineError) {
  const std::string dir = lm::test::tempDir("lua_safety_bin");
  const std::string path = dir + "/script.luac";
  // A chunk as string.dump writes it: the signature "\x1bLua", then anything.
  std::ofstream(path, std::ios::binary) << "\x1bLua\x54" << std::string(40, '\xff');
  std::string out;
  EXPECT_EQ(lm::test::runCli("run " + path, &out), 1) << out;
  EXPECT_NE(out.find("binary chunk"), std::string::npos) << out;
  EXPECT_EQ(out.find('\n'), out.size() - 1) << out;  // one line
}

// ---------- the sandbox ----------

TEST(LuaSandbox, OnlyTheSafeLibrariesAndLm) {
  expectSurvives("sandbox", R"lua(
    assert(io == nil and os == nil and debug == nil and package == nil, "a library is open")
    assert(loadfile == nil and dofile == nil and coroutine == nil)
    assert(lm.command == nil, "lm.command runs shell commands")
    assert(require("levelmorph") == lm and require("string") == string)
    local ok, err = pcall(require, "os")
    assert(not ok and err:find("not available in the sandbox"), err)
    assert(load(string.dump(function() end)) == nil)
    assert(string.format("%d", 3) == "3" and math.floor(2.5) == 2 and utf8.char(72) == "H" and #table.pack(1, 2) == 2)
    local s = lm.cube(1) - lm.sphere(0.6)
    assert(s:describe() == "difference(box:size=1, sphere:r=0.6)")
    assert(getmetatable(s) == "lm.Solid")
  )lua",
                 "--sandbox");
}

TEST(LuaSandbox, TheDefaultOpensTheStandardLibraries) {
  expectSurvives("default", R"lua(
    assert(io and os and debug and package and coroutine and loadfile and dofile and lm.command)
  )lua");
}

TEST(LuaSandbox, CxxApiTakesTheOption) {
  using nlohmann::json;
  const json r =
      lm::lua::runString("return {io = io ~= nil, lm = lm.sphere(1):describe()}", "s", {}, lm::lua::RunOptions{true});
  EXPECT_EQ(r["io"], false);
  EXPECT_EQ(r["lm"], "sphere:r=1");
  EXPECT_EQ(lm::lua::runString("return io ~= nil"), json(true));
}

// ---------- limits on the work a script asks for ----------

// An endless loop stops near the limit (tolerance: 2 s past a 1 s limit, for a loaded machine).
TEST(LuaLimits, TheTimeLimitStopsAnEndlessLoop) {
  lm::lua::RunOptions opt;
  opt.sandbox = true;
  opt.timeLimit = 1;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    lm::lua::runString("while true do end", "loop", {}, opt);
    ADD_FAILURE() << "ran to its end";
  } catch (const lm::Error& e) {
    EXPECT_NE(std::string(e.what()).find("time limit reached (1 s)"), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 3.0);
}

// The fuzzer's case: lm.voxelise at res = 2229 took over 30 s under the sanitizers, inside one lm call
// where no Lua instruction runs. These scripts run fewer instructions than the hook's interval (1000)
// and return a string (the result's conversion checks only tables), so a limit already spent can only
// be seen by the operations' own progress points.
TEST(LuaLimits, TheTimeLimitStopsLmOperationsAtTheirProgressPoints) {
  lm::lua::RunOptions opt;
  opt.timeLimit = 1e-9;
  for (const char* call :
       {"lm.voxelise, lm.sphere(1), {res = 32}", "lm.morph, lm.sphere(1), lm.cube(1), {res = 16, frames = 3}"}) {
    SCOPED_TRACE(call);
    const std::string code = std::string("local ok, err = pcall(") + call + ")\nreturn ok and 'ran' or err";
    const std::string r = lm::lua::runString(code, "op", {}, opt).get<std::string>();
    EXPECT_NE(r.find("time limit reached (1e-09 s)"), std::string::npos) << r;
  }
  // A large result is cut off too (each table is checked as it is converted).
  EXPECT_THROW(lm::lua::runString("return {{}}", "big", {}, opt), lm::Error);
  opt.timeLimit = 60;  // within the limit nothing changes
  EXPECT_GT(lm::lua::runString("return lm.voxelise(lm.sphere(1), {res = 16}):leaf_count()", "ok", {}, opt), 0);
}

TEST(LuaLimits, TheMemoryLimitRefusesALargeGridBeforeAllocating) {
  lm::lua::RunOptions opt;
  opt.memoryLimit = 16.0 * (1 << 20);
  try {
    lm::lua::runString("return lm.voxelise(lm.sphere(1), {res = 2000})", "big", {}, opt);
    ADD_FAILURE() << "a grid of about 1 GiB was made under a 16 MiB limit";
  } catch (const lm::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("res =: "), std::string::npos) << m;  // names the option, as every lattice error does
    EXPECT_NE(m.find("more than the 16 MiB this run allows"), std::string::npos) << m;
  }
  try {
    lm::lua::runString("return lm.morph(lm.sphere(1), lm.cube(1), {voxel = 0.001})", "big", {}, opt);
    ADD_FAILURE() << "the morph's lattice escaped the limit";
  } catch (const lm::Error& e) {
    EXPECT_NE(std::string(e.what()).find("this run allows"), std::string::npos) << e.what();
  }
  EXPECT_GT(lm::lua::runString("return lm.voxelise(lm.sphere(1), {res = 64}):leaf_count()", "ok", {}, opt), 0);
}

TEST(LuaLimits, TheCliTakesThem) {
  const Outcome o = runScript("loop", "while true do end", "--time-limit 0.5");
  EXPECT_EQ(o.code, 1) << o.output;
  EXPECT_NE(o.output.find("time limit reached (0.5 s)"), std::string::npos) << o.output;
  const Outcome m = runScript("big", "return lm.voxelise(lm.sphere(1), {res = 2000})", "--memory-limit 16");
  EXPECT_EQ(m.code, 1) << m.output;
  EXPECT_NE(m.output.find("this run allows"), std::string::npos) << m.output;
}

// ---------- deep trees (item 4) from Lua ----------

TEST(LuaDeepTrees, HundredThousandHolesInALoop) {
  using nlohmann::json;
  const json r = lm::lua::runString(R"lua(
    local s = lm.cube(2)
    local u = lm.sphere(0.01)
    for i = 1, 100000 do
      local h = lm.sphere(0.001):translate((i * 0.618) % 2 - 1, (i * 0.414) % 2 - 1, 0)
      s = s - h
      u = u + h
    end
    return {n = #s:describe(), d = s:distance(0, 0, 0.9), du = u:distance(0, 0, 0.9)}
  )lua");
  EXPECT_GT(r["n"].get<double>(), 100000 * 10);
  // Tolerance: (0, 0, 0.9) is 0.1 inside the cube's top face and no hole reaches it (all at z = 0).
  EXPECT_NEAR(r["d"].get<double>(), -0.1, 1e-12);
  EXPECT_GT(r["du"].get<double>(), 0.8);
}

}  // namespace
