"""Sphere to cube: the seed paper's first morph (GT2018-76862, Table 1), scripted in Python.

    PYTHONPATH=build/python python3 examples/python/sphere_to_cube.py [OUT_DIR] [RES] [FRAMES]

The same morph as examples/lua/sphere_to_cube.lua, with the same names: it must write the same bytes
(OUT_DIR/frames/*.stl and OUT_DIR/frames.csv); a ctest checks it.
"""
import math
import sys

import levelmorph as lm


def main(argv):
    out = argv[1] if len(argv) > 1 else "out/sphere_to_cube_py"
    res = int(argv[2]) if len(argv) > 2 else 48
    nframes = int(argv[3]) if len(argv) > 3 else 9

    sphere = lm.sphere(0.5)
    cube = lm.cube(0.8)

    frames = lm.morph(sphere, cube, frames=nframes, res=res, output=out)
    lm.write_frames(frames, out + "/frames.csv")

    for f in frames:
        print(f"frame {f.index:2d}  t={f.time:8.4f}  volume={f.volume:.5f}  area={f.area:.5f}  "
              f"genus={f.genus}  |T xor B|={f.symmetric_difference:.5f}")

    assert len(frames) == nframes, f"expected {nframes} frames, got {len(frames)}"
    # The front stops on the cube. The morph ends once its surface is within half a voxel of the cube, so
    # only samples in that half-voxel shell around the cube's 3.84 of area may still differ.
    shell = 3.84 * 0.5 * frames.voxel_size
    assert frames[-1].symmetric_difference < shell, "the last frame is not the cube"
    for f in frames:
        assert f.genus == 0 and f.watertight, f"frame {f.index} is not a closed sphere-like surface"
    v0, v1 = frames[0].volume, frames[-1].volume
    ball = 4 / 3 * math.pi * 0.125
    assert abs(v0 - ball) < 0.03 * ball, f"first frame volume {v0}"
    assert abs(v1 - 0.512) < 0.03 * 0.512, f"last frame volume {v1}"
    return {"frames": len(frames), "first_volume": v0, "last_volume": v1, "genus": frames[-1].genus}


if __name__ == "__main__":
    main(sys.argv)
