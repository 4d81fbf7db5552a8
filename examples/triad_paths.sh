#!/usr/bin/env bash
# The paper's figures 12-13: three parents, a cylinder (A, axis along the flow), a cone (B, apex upstream)
# and a cube (C), morphed along the paths A->B, B->C and C->A; the drag coefficient of every shape on each
# path from OpenFOAM (simpleFoam, k-omega SST, flow along +x).
#
#   examples/triad_paths.sh                     # 7 frames per path, Re 1e4: about 50 min on 2 cores
#   FRAMES=25 EVERY=5 NP=2 examples/triad_paths.sh
#   SIZE_DOMAIN=1 examples/triad_paths.sh       # size the domain on each path's end shapes first
#
# Output: $OUT/<path>/ (frames, summary.json, evaluation.json/.csv), $OUT/<path>_cases/frame_NNN.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
lm="${LEVELMORPH:-$root/build/apps/levelmorph/levelmorph}"
OUT="${OUT:-$root/out/triad_paths}"
FRAMES="${FRAMES:-7}"
EVERY="${EVERY:-1}"
RE="${RE:-1e4}"
NP="${NP:-1}"
ITER="${ITER:-400}"
[ -x "$lm" ] || { echo "build levelmorph first (scripts/test builds it) or set LEVELMORPH" >&2; exit 1; }
mkdir -p "$OUT"

# The same bounding size (1) for all three, centred at the origin, overlapping as the morph needs.
A="cylinder:r=0.5,h=1,rot=0,90,0"   # axis along x: the flat face meets the flow (l/d = 1)
B="cone:r=0.5,h=1,rot=0,-90,0"      # axis along x, apex upstream
C="box:size=1"
extra=()
[ -n "${SIZE_DOMAIN:-}" ] && extra+=(--size-domain)

declare -A src=([AB]="$A" [BC]="$B" [CA]="$C")
declare -A dst=([AB]="$B" [BC]="$C" [CA]="$A")
for path in AB BC CA; do
  echo "== path ${path:0:1} -> ${path:1:1}"
  "$lm" morph "${src[$path]}" "${dst[$path]}" --frames "$FRAMES" -o "$OUT/$path" -q
  "$lm" evaluate "$OUT/$path" --solver openfoam --case drag --re "$RE" --np "$NP" --iterations "$ITER" \
    --every "$EVERY" -o "$OUT/${path}_cases" "${extra[@]}"
done

echo
echo "Cd along each path (Re $RE; A cylinder, B cone, C cube)"
python3 - "$OUT" <<'PY'
import csv, os, sys
d = sys.argv[1]
rows = {p: list(csv.DictReader(open(os.path.join(d, p, "evaluation.csv")))) for p in ("AB", "BC", "CA")}
n = max(len(r) for r in rows.values())
print(f"{'frame':>5} " + " ".join(f"{p[0] + '->' + p[1]:>8}" for p in rows))
for k in range(n):
    cells = []
    for p, r in rows.items():
        cells.append(f"{float(r[k]['cd']):8.4f}" if k < len(r) and r[k]["cd"] else f"{'-':>8}")
    idx = next(r[k]["index"] for r in rows.values() if k < len(r))
    print(f"{idx:>5} " + " ".join(cells))
best = min(((float(x["cd"]), p, x["index"]) for p, r in rows.items() for x in r if x["cd"]), default=None)
if best:
    print(f"lowest Cd {best[0]:.4f}: path {best[1][0]}->{best[1][1]}, frame {best[2]}")
PY
