#!/usr/bin/env python3
"""The issue's whole-morph benchmark: `levelmorph morph` sphere (r 0.5) -> cube (side 0.8) with 25 frames
written (STL + VTP + summary), at N = 100, 200, 400 voxels across the box, against OpenVDB's
LevelSetMorphing on the same case run by bench_morph_openvdb in this same script (its converged morph
without any frame written, so the ratio understates our lead).

Prints medians over the repetitions of wall and CPU seconds, peak RSS, files written and our stage
times (timing.json); then time(N) growth exponents and the ratios to OpenVDB.

usage: bench/morph_frames.py [--build DIR] [--sizes 100,200,400] [--reps 3] [--openvdb 100,200 | --openvdb none]
                             [--formats stl,vtp]
Sizes above 400 run once. --formats is passed to `levelmorph morph` (STL only keeps N >= 1000 on disk).
"""
import argparse
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_child(cmd, env=None):
    """Runs cmd; returns (wall s, cpu s of the child, peak RSS MiB, stdout)."""
    start = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    out, err = proc.stdout.read(), proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.monotonic() - start
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"morph_frames: {' '.join(cmd)} failed:\n{err}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024, out


def ours(lm, n, reps, work, formats="stl,vtp"):
    rows = []
    for _ in range(reps):
        out = os.path.join(work, f"m{n}")
        shutil.rmtree(out, ignore_errors=True)
        wall, cpu, rss, _ = run_child([lm, "morph", "sphere:r=0.5", "box:size=0.8", "--res", str(n), "--formats",
                                       formats, "-q", "-o", out])
        summary = json.load(open(os.path.join(out, "summary.json")))
        stages = json.load(open(os.path.join(out, "timing.json")))
        size = sum(os.path.getsize(os.path.join(d, f)) for d, _, fs in os.walk(out) for f in fs)
        rows.append({"wall": wall, "cpu": cpu, "rss": rss, "mb": size / 2**20, "stages": stages,
                     "frames": len(summary["frames"]), "dist": summary["frames"][-1]["max_distance_to_target_voxels"]})
        shutil.rmtree(out, ignore_errors=True)
    med = {k: statistics.median(r[k] for r in rows) for k in ("wall", "cpu", "rss", "mb", "dist")}
    med["stages"] = {s: statistics.median(r["stages"][s] for r in rows) for s in rows[0]["stages"]}
    med["frames"] = rows[0]["frames"]
    return med


def openvdb(bench, n):
    """OpenVDB's converged morph at N (wall s, cpu s), from bench_morph_openvdb's table."""
    _, _, _, out = run_child([bench, "--only", "openvdb", "--n", str(n), "--reps", "1"])
    for line in out.splitlines():
        f = line.split()
        if len(f) > 4 and f[0] == str(n) and f[1] == "openvdb":  # N engine steps wall cpu ...
            return float(f[3]), float(f[4])
    sys.exit("morph_frames: no openvdb row in bench_morph_openvdb's output:\n" + out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--bench-build", default=os.path.join(ROOT, "build-bench"))
    ap.add_argument("--sizes", default="100,200,400")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--openvdb", default="100,200")
    ap.add_argument("--formats", default="stl,vtp")
    a = ap.parse_args()
    lm = os.path.join(a.build, "apps", "levelmorph", "levelmorph")
    sizes = [int(s) for s in a.sizes.split(",")]
    work = tempfile.mkdtemp(prefix="lm-bench-")
    print(f"levelmorph morph sphere -> cube, 25 frames written ({a.formats}), OMP threads {os.environ.get('OMP_NUM_THREADS', 'all')}, "
          f"load {os.getloadavg()[0]:.1f}")
    print(f"{'N':>5} {'wall s':>8} {'cpu s':>8} {'RSS MiB':>8} {'files MiB':>9} {'dist vox':>8}  stages (s)")
    res = {}
    for n in sizes:
        m = ours(lm, n, a.reps if n <= 400 else 1, work, a.formats)
        res[n] = m
        st = " ".join(f"{k} {v:.2f}" for k, v in m["stages"].items())
        print(f"{n:>5} {m['wall']:8.2f} {m['cpu']:8.2f} {m['rss']:8.0f} {m['mb']:9.0f} {m['dist']:8.3f}  {st}")
    for lo, hi in zip(sizes, sizes[1:]):
        e = math.log(res[hi]["wall"] / res[lo]["wall"]) / math.log(hi / lo)
        print(f"growth {lo}->{hi}: wall ~ N^{e:.2f}")
    if a.openvdb != "none":
        bench = os.path.join(a.bench_build, "bench", "bench_morph_openvdb")
        for n in [int(s) for s in a.openvdb.split(",")]:
            t, tc = openvdb(bench, n)
            m = res[n] if n in res else ours(lm, n, a.reps, work, a.formats)
            print(f"N={n}: OpenVDB LevelSetMorphing {t:.2f} s wall, {tc:.2f} s cpu (no frame written) / levelmorph "
                  f"{m['wall']:.2f} s wall, {m['cpu']:.2f} s cpu (25 frames written) = {t / m['wall']:.1f}x wall, "
                  f"{tc / m['cpu']:.1f}x cpu")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
