#!/usr/bin/env bash
# The paper's three-parent case (GT2018-76862, figures 12-14): cylinder, cone and cube, optimised by the
# micro-GA with a geometric objective (symmetric-difference volume to a sphere none of them equals), then
# the report. Quick enough for CI at the default settings below; raise RES/FRAMES for the paper's 1/100
# lattice and 25 frames.
#   examples/triad_optimize.sh [RUN_DIR]          (LEVELMORPH=path/to/levelmorph to pick the binary)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
lm="${LEVELMORPH:-$root/build/apps/levelmorph/levelmorph}"
run="${1:-$root/build/examples/triad_optimize}"
RES="${RES:-32}" FRAMES="${FRAMES:-7}" EXPLORE="${EXPLORE:-2}"
mkdir -p "$(dirname "$run")"
ref="$(dirname "$run")/triad_reference_sphere.stl"
"$lm" extract sphere:r=0.5 --res 60 -o "$ref" >/dev/null 2>&1
"$lm" optimize cylinder:r=0.5,h=1 cone:r=0.5,h=1 box:size=1 -o "$run" \
  --objective symmetric_difference --reference "$ref" --eval-res 48 \
  --res "$RES" --frames "$FRAMES" --threshold 0.02 --explore "$EXPLORE" --seed 1 \
  --export-csv "$run/shapes.csv"
# The run is resumable: the same command again serves every shape from RUN/store.sqlite.
test -s "$run/report.html"
echo "open $run/report.html"
