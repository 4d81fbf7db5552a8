#!/usr/bin/env bash
# The paper's figure 11: a sphere (r = 0.5) morphing into a cube (side 0.8), the drag coefficient of every
# intermediate shape from OpenFOAM (simpleFoam, k-omega SST, flow along +x, the cube face-on).
#
#   examples/sphere_to_cube_drag.sh                 # 11 frames, Re 1e4, serial: about 25 min on 2 cores
#   FRAMES=25 EVERY=5 RE=3e4 NP=2 examples/sphere_to_cube_drag.sh
#   SIZE_DOMAIN=1 examples/sphere_to_cube_drag.sh   # first size the domain on the end shapes (the paper's way)
#
# Output: $OUT/morph (frames, morph.pvd, summary.json, evaluation.json/.csv) and $OUT/cases/frame_NNN (one
# ordinary OpenFOAM case per frame: open case.foam in ParaView, rerun with ./Allrun).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
lm="${LEVELMORPH:-$root/build/apps/levelmorph/levelmorph}"
OUT="${OUT:-$root/out/sphere_to_cube_drag}"
FRAMES="${FRAMES:-11}"
EVERY="${EVERY:-1}"
RE="${RE:-1e4}"
NP="${NP:-1}"
ITER="${ITER:-400}"
[ -x "$lm" ] || { echo "build levelmorph first (scripts/test builds it) or set LEVELMORPH" >&2; exit 1; }
mkdir -p "$OUT"

start=$(date +%s)
"$lm" morph "sphere:r=0.5" "box:size=0.8" --frames "$FRAMES" -o "$OUT/morph" -q
morphed=$(date +%s)
extra=()
[ -n "${SIZE_DOMAIN:-}" ] && extra+=(--size-domain)
"$lm" evaluate "$OUT/morph" --solver openfoam --case drag --re "$RE" --np "$NP" --iterations "$ITER" \
  --every "$EVERY" -o "$OUT/cases" "${extra[@]}"
done_=$(date +%s)

echo
echo "Cd along sphere -> cube (Re $RE; morph $((morphed - start)) s, flow $((done_ - morphed)) s)"
python3 - "$OUT/morph" <<'PY'
import csv, json, sys, os
d = sys.argv[1]
summary = {f["index"]: f for f in json.load(open(os.path.join(d, "summary.json")))["frames"]}
print(f"{'frame':>5} {'volume':>8} {'Cd':>7} {'cells':>7} {'iter':>5} {'time s':>7}  status")
for r in csv.DictReader(open(os.path.join(d, "evaluation.csv"))):
    i = int(r["index"])
    cd = f"{float(r['cd']):.4f}" if r["cd"] else "-"
    print(f"{i:>5} {summary[i]['volume']:>8.4f} {cd:>7} {r['cells'] or '-':>7} {r['iterations'] or '-':>5} "
          f"{float(r['seconds']):>7.0f}  {r['status']} {r['reason']}")
PY
