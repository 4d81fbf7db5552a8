#!/usr/bin/env bash
# The paper's film-cooling run (GT2018-76862, figures 15-19): square, circle and triangle exits of equal
# area morph into each other inside the plate's upper half; every frame is meshed and solved with OpenFOAM
# (rhoSimpleFoam k-omega SST at table 2's conditions) and the micro-GA keeps the Pareto front of adiabatic
# effectiveness eta (maximised) against coolant mass flow (minimised). With two objectives the first
# exploration morphs the best-eta shape with the best-mass-flow shape (the paper's S1 x S2 -> S3). The
# report shows eta against mass flow for every shape with the front (figure 18), eta on the test surface of
# the square parent and the best shape (figure 19) and the eta(x/D) curves.
#   examples/film_cooling_optimize.sh [RUN_DIR]     (LEVELMORPH=path/to/levelmorph to pick the binary)
# Each evaluation is a few minutes on the coarse mesh (docs/FLOW.md); the defaults below (5 frames per
# path, at most 2 generations, one exploration) make it a run of one to two hours on 2 cores (FRAMES=4
# JOBS=2: 25 evaluations in 78 min on 2 shared cores, 2026-12-25). Raise FRAMES to
# 25 and MESH to fine (with EXECUTOR=slurm) for the paper's size. The run resumes where it stopped.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
lm="${LEVELMORPH:-$root/build/apps/levelmorph/levelmorph}"
run="${1:-$root/out/film_cooling}"
FRAMES="${FRAMES:-5}" GENERATIONS="${GENERATIONS:-2}" EXPLORE="${EXPLORE:-1}" MESH="${MESH:-coarse}"
JOBS="${JOBS:-1}" EXECUTOR="${EXECUTOR:-local}" NP="${NP:-1}"
parents="$run/parents"
mkdir -p "$run"
# The parents, with the case's default geometry (D = 1 mm, 35 degrees, L/D 3.5, P/D 3), at D/32.
"$lm" run "$root/examples/lua/film_cooling_parents.lua" "$parents" 32
# The morph runs on the hole alone at D/32 (the paper: a finer lattice than the drag cases, the holes
# being small); the region (the exit part) is the case's default.
"$lm" optimize "$parents/square.stl" "$parents/circle.stl" "$parents/triangle.stl" -o "$run/run" \
  --solver openfoam --case film-cooling --mesh "$MESH" --np "$NP" \
  --objective eta:max --objective mdot:min \
  --voxel 3.125e-5 --frames "$FRAMES" \
  --max-generations "$GENERATIONS" --explore "$EXPLORE" --seed 1 \
  --executor "$EXECUTOR" -j "$JOBS" --export-csv "$run/run/shapes.csv"
test -s "$run/run/report.html"
echo "open $run/run/report.html"
