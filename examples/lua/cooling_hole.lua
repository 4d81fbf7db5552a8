-- Film-cooling hole shapes (GT2018-76862, figure 15): a round hole, inclined at 35 degrees, joins a plenum
-- below a plate to the mainstream above it. Its exit half (the upper half of the plate, the "red region")
-- morphs into a square or a triangular hole of the same area while the round metering section, the plenum
-- and the mainstream stay: the target is only the new hole, and the region keeps the rest.
--   levelmorph run examples/lua/cooling_hole.lua [OUT_DIR] [square|triangle] [RES] [FRAMES]
-- Writes OUT_DIR/frames/frame_NNN.stl (the fluid domain of each shape: mesh it with snappyHexMesh),
-- .vtp, morph.pvd, summary.json/.csv.
local lm = require("levelmorph")

local out = arg[1] or "out/cooling_hole"
local exit = arg[2] or "square"
local res = tonumber(arg[3] or "140")
local nframes = tonumber(arg[4] or "5")

local r, len, tilt = 0.05, 0.5, 55      -- hole radius, length; axis 55 degrees off vertical (35 off the plate)
local mainstream = lm.box(0.9, 0.3, 0.2):translate(0.15, 0, 0.25)  -- z in [0.15, 0.35]
local plenum = lm.box(0.6, 0.3, 0.2):translate(-0.1, 0, -0.15)      -- z in [-0.25, -0.05]
local function hole(s) return s:rotate(0, tilt, 0):translate(0, 0, 0.05) end
local round = hole(lm.cylinder(r, len))
local area = math.pi * r * r
local target
if exit == "square" then
  local side = math.sqrt(area)
  target = hole(lm.box(side, side, len))
elseif exit == "triangle" then
  target = hole(lm.prism(math.sqrt(4 * area / math.sqrt(3)), len))
else
  error("exit shape must be square or triangle, got '" .. exit .. "'")
end
local exitHalf = lm.box(0.5, 0.24, 0.1):translate(0, 0, 0.1)        -- the plate's upper half, z in [0.05, 0.15]

local frames = lm.morph(mainstream + plenum + round, target,
                        {frames = nframes, res = res, region = exitHalf, output = out})
for _, f in ipairs(frames) do
  print(string.format("frame %d  t=%7.4f  volume=%.6f  area=%.5f  genus=%d  distance to the %s hole %.2f voxels",
                      f.index, f.time, f.volume, f.area, f.genus, exit, f.max_distance))
end
assert(frames.converged, "the exit did not converge: " .. (frames.note or ""))
for _, f in ipairs(frames) do
  -- One fluid domain (plenum, hole and mainstream in one piece): closed and of genus 0 in every frame.
  assert(f.watertight and f.genus == 0, "frame " .. f.index .. " is not one closed domain")
end
return {frames = #frames, converged = frames.converged, first_volume = frames[1].volume,
        last_volume = frames[#frames].volume, last_distance = frames[#frames].max_distance}
