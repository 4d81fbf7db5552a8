"""Morph and evaluate (GT2018-76862, section 2.4 and fig. 8): morph once, then evaluate every frame.

    PYTHONPATH=build/python python3 examples/python/morph_and_evaluate.py [OUT_DIR] [RES] [FRAMES]

The "solver" here is a Python function of the frame's STL -- the frontal area seen by a flow along +x
(the projected area, a crude drag proxy) and the volume -- wrapped by lm.objective into the same evaluator
interface that the OpenFOAM back end and the optimiser use. Replace it by a call to a real solver.
"""
import sys

import numpy as np

import levelmorph as lm


def frontal_area(mesh):
    """Area of the shadow on the yz plane: half the sum of |n_x| dA over a closed surface."""
    v, t = mesh.vertices(), mesh.triangles()
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    n = np.cross(b - a, c - a)  # 2 * area * unit normal
    return 0.25 * float(np.abs(n[:, 0]).sum())


def solver(stl_path, work_dir):
    mesh = lm.read_mesh(stl_path)
    return {"frontal_area": frontal_area(mesh), "volume": mesh.info()["volume"]}


def main(argv):
    out = argv[1] if len(argv) > 1 else "out/morph_and_evaluate"
    res = int(argv[2]) if len(argv) > 2 else 40
    nframes = int(argv[3]) if len(argv) > 3 else 6

    cylinder = lm.cylinder(0.4, 1.0).rotate(0, 90, 0)  # axis along the flow (x)
    cone = lm.cone(0.5, 1.0).rotate(0, 90, 0)
    frames = lm.morph(cylinder, cone, frames=nframes, res=res, output=out, meshes=True)
    drag = lm.objective(solver, ["frontal_area", "volume"], "python:frontal-area")

    results = []
    for f in frames:
        e = lm.evaluate(drag, f.mesh, work_dir=f"{out}/eval/frame_{f.index:03d}")
        assert e.ok, e.reason
        results.append(e.objectives)
        print(f"frame {f.index}: frontal area {e.objectives['frontal_area']:.4f}, volume {e.objectives['volume']:.4f}")

    # Both parents face the flow with a disc: radius 0.4 for the cylinder, 0.5 for the cone's base (whose
    # sharp rim the voxels round off by about a voxel); the shadow grows along the path.
    assert len(results) == nframes
    assert abs(results[0]["frontal_area"] - np.pi * 0.4 ** 2) < 0.03 * np.pi * 0.4 ** 2
    assert abs(results[-1]["frontal_area"] - np.pi * 0.5 ** 2) < 0.10 * np.pi * 0.5 ** 2
    areas = [r["frontal_area"] for r in results]
    assert areas == sorted(areas)
    best = min(range(nframes), key=lambda i: results[i]["frontal_area"] / results[i]["volume"])
    print(f"best frontal area per volume: frame {best}")
    return results


if __name__ == "__main__":
    main(sys.argv)
