-- Sphere to cube: the seed paper's first morph (GT2018-76862, Table 1), scripted.
--   levelmorph run examples/lua/sphere_to_cube.lua [OUT_DIR] [RES] [FRAMES]
-- Writes OUT_DIR/frames/frame_NNN.stl (+ .vtp, morph.pvd, summary.json/.csv) and OUT_DIR/frames.csv
-- (every frame record at full precision). examples/python/sphere_to_cube.py does the same morph and
-- must write the same bytes (a ctest checks it).
local lm = require("levelmorph")

local out = arg[1] or "out/sphere_to_cube"
local res = tonumber(arg[2] or "48")
local nframes = tonumber(arg[3] or "9")

local sphere = lm.sphere(0.5)
local cube = lm.cube(0.8)

local frames = lm.morph(sphere, cube, {frames = nframes, res = res, output = out})
lm.write_frames(frames, out .. "/frames.csv")

for _, f in ipairs(frames) do
  print(string.format("frame %2d  t=%8.4f  volume=%.5f  area=%.5f  genus=%d  |T xor B|=%.5f",
                      f.index, f.time, f.volume, f.area, f.genus, f.symmetric_difference))
end

-- What the morph must give: all frames, closed genus-0 surfaces, volume from the sphere's to the cube's.
local pi = math.pi
assert(#frames == nframes, "expected " .. nframes .. " frames, got " .. #frames)
-- The morph ends once its surface is within half a voxel of the cube, so only samples in that half-voxel
-- shell around the cube's 3.84 of area may still differ.
assert(frames[#frames].symmetric_difference < 3.84 * 0.5 * frames.voxel_size, "the last frame is not the cube")
for _, f in ipairs(frames) do
  assert(f.genus == 0 and f.watertight, "frame " .. f.index .. " is not a closed sphere-like surface")
end
local v0, v1 = frames[1].volume, frames[#frames].volume
assert(math.abs(v0 - 4 / 3 * pi * 0.125) < 0.03 * 4 / 3 * pi * 0.125, "first frame volume " .. v0)
assert(math.abs(v1 - 0.512) < 0.03 * 0.512, "last frame volume " .. v1)

return {frames = #frames, first_volume = v0, last_volume = v1, genus = frames[#frames].genus,
        converged = frames.converged, voxel_size = frames.voxel_size}
