-- Pin fins in a cooling passage (GT2018-76862, section "Region-restricted morphing"): three round pins
-- span the gap between two walls and morph into diamonds (squares turned 45 degrees) of the same
-- cross-section area. The target is the diamonds alone, as a designer's STL of them would be; the region,
-- the gap between the walls, keeps the walls.
--   levelmorph run examples/lua/pin_fins.lua [OUT_DIR] [RES] [FRAMES]
local lm = require("levelmorph")

local out = arg[1] or "out/pin_fins"
local res = tonumber(arg[2] or "120")
local nframes = tonumber(arg[3] or "5")

local walls = lm.box(1.0, 0.5, 0.05):translate(0, 0, -0.175) + lm.box(1.0, 0.5, 0.05):translate(0, 0, 0.175)
local r, h = 0.07, 0.34                              -- pins span the 0.3 gap and end inside the walls
local side = math.sqrt(math.pi) * r                  -- the diamond's side for the same area
local pins, diamonds
for _, x in ipairs({-0.25, 0, 0.25}) do
  local p = lm.cylinder(r, h):translate(x, 0, 0)
  local d = lm.box(side, side, h):rotate(0, 0, 45):translate(x, 0, 0)
  pins = pins and pins + p or p
  diamonds = diamonds and diamonds + d or d
end
local gap = lm.box(1.0, 0.5, 0.3)

local frames = lm.morph(walls + pins, diamonds, {frames = nframes, res = res, region = gap, output = out})
for _, f in ipairs(frames) do
  print(string.format("frame %d  t=%7.4f  volume=%.6f  area=%.5f  genus=%d  distance to the diamonds %.2f voxels",
                      f.index, f.time, f.volume, f.area, f.genus, f.max_distance))
end
assert(frames.converged, "the pins did not converge: " .. (frames.note or ""))
-- Walls joined by three pins: one closed solid of genus 2 (two independent loops through the pins).
for _, f in ipairs(frames) do
  assert(f.watertight and f.genus == 2, "frame " .. f.index .. ": genus " .. f.genus)
end
return {frames = #frames, converged = frames.converged, first_volume = frames[1].volume,
        last_volume = frames[#frames].volume}
