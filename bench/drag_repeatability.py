#!/usr/bin/env python3
"""Repeatability of the OpenFOAM drag evaluation: the same shape moved by a fraction of a cell.

Each shape is rasterised and extracted again at its position and moved by fractions f of the default
mesh's surface cell (L/16), and evaluated on the default mesh (Re 1e4, k-omega SST). A plain move changes
nothing: the morph lattice is centred on the shape (SdfGrid::covering) and the drag case's background mesh
starts from the body's bounds (planCase), so both would move with it. So the move is made relative to both:
  - the morph lattice stays in world space where a workflow's lattice lies for the unmoved shape
    (extract --anchor on SdfGrid::covering's samples), so f = 0 is the workflow's own STL and a moved shape
    is sampled anew along x. (Until 2026-12-25 the lattice moved f voxels against the shape on every axis,
    and f = 0 put a box's faces exactly on samples: an STL no workflow makes, docs/FLOW.md.)
  - the flow mesh stays where the unmoved shape's was: --upstream is set so the inlet (and with it every
    background cell face in x) is where it was, and the shape sits f surface cells further along x.
  - planCase puts the body's front on a cell face (whole background cells from the inlet); --shift D moves
    the flow mesh D surface cells further upstream for every offset alike, to tell the flow mesh's position
    from the STL's (docs/FLOW.md, "Sharp front faces"). --follow lets the flow mesh follow each moved STL
    instead (planCase's placement, a design run's): then only the STL's own sampling changes.
Prints one row per shape and offset and each shape's spread (max - min) / mean of Cd. Written for
docs/FLOW.md ("Repeatability"); results land in OUT/<shape>_<f>/ (the STL, the case, evaluation.json).

  bench/drag_repeatability.py                      # 4 shapes x 8 offsets, default mesh: ~12 min unloaded
  bench/drag_repeatability.py --shapes sphere,cube --offsets 0,0.5
  bench/drag_repeatability.py --mesh-only          # snappyHexMesh only: cells and layer coverage (seconds)
  bench/drag_repeatability.py --shapes demo --demo-run out/demo/run   # the best shape of a demo run
  LEVELMORPH=build-asan/apps/levelmorph/levelmorph bench/drag_repeatability.py --out /tmp/rep  # another build
"""
import argparse
import json
import os
import struct
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LM = os.environ.get("LEVELMORPH", os.path.join(ROOT, "build", "apps", "levelmorph", "levelmorph"))

# Size 1 each; voxel sizes are the workflows' morph lattices: examples/triad_paths.sh morphs at the default
# --res 100 over a unit box (0.01), the demo at --res 48 (its summary.json: voxel_size 1/48).
SHAPES = {
    "sphere": ("sphere:r=0.5", 0.01),
    "cube": ("box:size=1", 0.01),
    "cylinder": ("cylinder:r=0.5,h=1,rot=0,90,0", 0.01),
    "cone": ("cone:r=0.5,h=1,rot=0,-90,0", 0.01),
    "demo": (None, 1.0 / 48),  # the demo's best shape: --demo-run's lowest-Cd shape (best_of_run)
}
UPSTREAM = 3.5  # DomainOptions::upstream, in body sizes
BACKGROUND_CELLS, SURFACE_LEVEL = 2, 3  # the default mesh preset: surface cell L / (2 * 2^3)


def best_of_run(run_dir):
    """The STL of the lowest-Cd done shape of a drag run (RUN/shapes.csv, as `levelmorph optimize` writes it)."""
    import csv
    table = os.path.join(run_dir, "shapes.csv")
    try:
        rows = [r for r in csv.DictReader(open(table)) if r["status"] == "done" and r["cd"]]
    except (OSError, KeyError) as e:
        sys.exit(f"{table}: cannot read the demo's shapes ({e}); run scripts/demo or give --demo-run")
    if not rows:
        sys.exit(f"{table}: no done shape with a cd")
    return min(rows, key=lambda r: float(r["cd"]))["stl"]


def read_stl(path):
    with open(path, "rb") as f:
        data = f.read()
    n = struct.unpack_from("<I", data, 80)[0]
    if 84 + 50 * n != len(data):
        sys.exit(f"{path}: not a binary STL")
    return data, n


def stl_bounds(path):
    data, n = read_stl(path)
    lo, hi = [float("inf")] * 3, [-float("inf")] * 3
    for t in range(n):
        v = struct.unpack_from("<9f", data, 84 + 50 * t + 12)
        for c in range(9):
            lo[c % 3], hi[c % 3] = min(lo[c % 3], v[c]), max(hi[c % 3], v[c])
    return lo, hi


def lattice_sample(path, h):
    """A sample of the lattice an STL was extracted on: marching cubes puts each vertex on a lattice line,
    so on each axis most vertices' coordinates are samples (the mode of coordinate mod h)."""
    from collections import Counter
    data, n = read_stl(path)
    counts = [Counter(), Counter(), Counter()]
    for t in range(n):
        v = struct.unpack_from("<9f", data, 84 + 50 * t + 12)
        for c in range(9):
            counts[c % 3][round((v[c] / h) % 1.0, 3) % 1.0] += 1
    return [counts[a].most_common(1)[0][0] * h for a in range(3)]


def translate_stl(src, dst, d):
    data, n = read_stl(src)
    out = bytearray(data)
    for t in range(n):
        off = 84 + 50 * t + 12
        v = list(struct.unpack_from("<9f", data, off))
        struct.pack_into("<9f", out, off, *[v[c] + d[c % 3] for c in range(9)])
    with open(dst, "wb") as f:
        f.write(out)


def run(argv, log):
    with open(log, "w") as f:
        r = subprocess.run(argv, stdout=f, stderr=subprocess.STDOUT)
    return r.returncode


def surface_cell(level):
    """The surface cell of the drag mesh at this snappyHexMesh level, for a unit body."""
    return 1.0 / (BACKGROUND_CELLS * 2**level)


def workflow_anchor(spec, h, out):
    """A sample of the lattice a workflow rasterises the unmoved shape on: an STL's own (marching cubes put
    its vertices on it), or for a primitive the lattice `extract` centres on it (SdfGrid::covering)."""
    if spec.endswith(".stl"):
        return lattice_sample(spec, h)
    os.makedirs(out, exist_ok=True)
    ref = os.path.join(out, "unmoved.stl")
    if run([LM, "extract", spec, "--voxel", f"{h:.9g}", "-q", "-o", ref], os.path.join(out, "extract.log")) != 0:
        sys.exit(f"extract failed: see {out}/extract.log")
    return lattice_sample(ref, h)


def make_stl(f, out, spec, h, cell, anchor):
    """The shape moved by f surface cells in x and rasterised again on the unmoved shape's lattice (`anchor`
    one of its samples): f = 0 is the workflow's own STL, a moved shape is sampled anew, dx / h voxels along x."""
    os.makedirs(out, exist_ok=True)
    stl = os.path.join(out, "shape.stl")
    # f surface cells for a unit body; the body size of each STL is within a voxel of 1.
    dx = f * cell
    if spec.endswith(".stl"):
        moved = os.path.join(out, "moved_input.stl")
        translate_stl(spec, moved, [dx, 0, 0])
        src = moved
    else:
        src = f"{spec},at={dx:.9g},0,0"
    a = ",".join(f"{c:.9g}" for c in anchor)
    if run([LM, "extract", src, "--voxel", f"{h:.9g}", "--anchor", a, "-q", "-o", stl],
           os.path.join(out, "extract.log")) != 0:
        sys.exit(f"extract failed: see {out}/extract.log")
    return stl, dx


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--shapes", default="sphere,cube,cylinder,demo")
    # Eight offsets: the three the study began with (0, 1/3, 1/2) missed the demo's shape's largest spread,
    # which lies between them (docs/FLOW.md, "Repeatability").
    ap.add_argument("--offsets", default="0,0.125,0.25,0.375,0.5,0.625,0.75,0.875",
                    help="fractions of the surface cell")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "drag_repeatability"))
    ap.add_argument("--demo-run", default=os.path.join(ROOT, "out", "demo", "run"),
                    help="the run whose best shape is 'demo' (default: scripts/demo's)")
    ap.add_argument("--mesh-only", action="store_true", help="write each case and run only ./Allrun mesh")
    ap.add_argument("--surface-level", type=int, default=SURFACE_LEVEL,
                    help="evaluate at this snappyHexMesh surface level; the offsets are fractions of its cell")
    ap.add_argument("--shift", type=float, default=0.0,
                    help="move the flow mesh this fraction of the surface cell upstream of where planCase puts it "
                         "(the front of the body's box on a cell face), for every offset alike")
    ap.add_argument("--follow", action="store_true",
                    help="let the flow mesh follow each moved STL (planCase's own placement, as a design run has "
                         "it): only the STL's sampling changes against the mesh (docs/FLOW.md, \"Averaging over "
                         "placements\")")
    ap.add_argument("--voxel-scale", type=float, default=1.0,
                    help="rasterise each shape on a lattice this many times the workflow's voxel (0.5: twice as "
                         "fine), to see the STL's own share of the spread")
    ap.add_argument("extra", nargs="*", help="more evaluate options after --, e.g. -- --layers 4")
    args = ap.parse_args()
    if not os.access(LM, os.X_OK):
        sys.exit(f"no levelmorph at {LM}: build it or set LEVELMORPH")
    offsets = [float(x) for x in args.offsets.split(",")]
    cell = surface_cell(args.surface_level)
    rows = []
    for name in args.shapes.split(","):
        if name not in SHAPES:
            sys.exit(f"--shapes: unknown shape '{name}' (known: {', '.join(SHAPES)})")
        spec, h = SHAPES[name]
        h *= args.voxel_scale
        if spec is None:
            spec = best_of_run(args.demo_run)
        inlet = None
        anchor = workflow_anchor(spec, h, os.path.join(args.out, f"{name}_lattice"))
        for f in offsets:
            out = os.path.join(args.out, f"{name}_{f:.3f}")
            stl, dx = make_stl(f, out, spec, h, cell, anchor)
            lo, hi = stl_bounds(stl)
            size = max(hi[c] - lo[c] for c in range(3))
            if inlet is None:  # the first offset's inlet; the later ones keep it (and the cell faces in x)
                inlet = lo[0] - UPSTREAM * size
            upstream = (lo[0] - inlet + args.shift * cell) / size
            if args.follow:
                upstream = UPSTREAM + args.shift * cell / size
            case = os.path.join(out, "case")
            argv = [LM, "evaluate", stl, "--solver", "openfoam", "--case", "drag", "--re", "1e4",
                    "--upstream", f"{upstream:.9g}", "-o", case] + args.extra
            if args.surface_level != SURFACE_LEVEL:
                argv += ["--surface-level", str(args.surface_level)]
            if args.mesh_only:
                argv += ["--iterations", "1", "--fixed-iterations"]
            code = run(["nice", "-n", "5"] + argv, os.path.join(out, "evaluate.log"))
            try:
                ev = json.load(open(os.path.join(case, "evaluation.json")))
            except (OSError, ValueError):
                ev = {"status": f"no evaluation.json (exit {code})", "diagnostics": {}, "objectives": {}}
            d = ev.get("diagnostics", {})
            rows.append({"shape": name, "f": f, "dx": dx, "cd": ev.get("objectives", {}).get("cd"),
                         "cells": d.get("cells"), "it": d.get("iterations"), "conv": d.get("converged"),
                         "cov": d.get("layer_coverage"), "ext": d.get("layer_extruded_percent"),
                         "status": ev.get("status"), "seconds": ev.get("seconds")})
            r = rows[-1]
            print(f"# {name} f={f:.3f} dx={dx:.5f} upstream={upstream:.6f}: {r['status']} cd={r['cd']} "
                  f"cells={r['cells']} coverage={r['cov']} ({r['seconds']} s)", flush=True)
    print(f"\n{'shape':<9} {'offset':>6} {'Cd':>7} {'cells':>6} {'iter':>5} {'conv':>4} {'cover':>6} "
          f"{'extr%':>6}")
    for r in rows:
        cd = f"{r['cd']:.4f}" if isinstance(r["cd"], (int, float)) and not args.mesh_only else "-"
        print(f"{r['shape']:<9} {r['f']:>6.3f} {cd:>7} {int(r['cells'] or 0):>6} {int(r['it'] or 0):>5} "
              f"{'yes' if r['conv'] else 'no':>4} {(r['cov'] or -1) * 100:>5.1f}% {r['ext'] or -1:>6.1f}")
    if args.mesh_only:
        return
    print(f"\n{'shape':<9} {'spread':>7} {'min cover':>9}")
    for name in dict.fromkeys(r["shape"] for r in rows):
        cds = [r["cd"] for r in rows if r["shape"] == name and isinstance(r["cd"], (int, float))]
        covs = [r["cov"] for r in rows if r["shape"] == name and isinstance(r["cov"], (int, float))]
        if len(cds) >= 2:
            spread = (max(cds) - min(cds)) / (sum(cds) / len(cds))
            print(f"{name:<9} {spread * 100:>6.2f}% {min(covs) * 100 if covs else -1:>8.1f}%")


if __name__ == "__main__":
    main()
