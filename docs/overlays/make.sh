#!/usr/bin/env bash
# Remakes docs/overlays/<preset>.png: the ground truth (masks, boxes, part frames: x red, y green,
# z blue) of 4 test-seen views of one benchmark, drawn by dfgap-viz, in a 2x2 grid (halved when
# wider than 1000 px).
# Usage: docs/overlays/make.sh <benchmark root> <preset name> [build dir]
set -euo pipefail
root=$1 preset=$2 build=${3:-build}
split=$root/test-seen
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# The first view of each of the first 4 objects: 4 different objects and categories.
mapfile -t views < <(grep '_0_0$' "$split/index.txt" | head -4)
for v in "${views[@]}"; do "$build/eval/dfgap-viz" --split "$split" --view "$v" --out "$tmp/$v.png" >/dev/null; done
/usr/bin/python3 - "$tmp" "$(dirname "$0")/$preset.png" "${views[@]}" <<'PY'
import sys, cv2, numpy as np
tmp, out, names = sys.argv[1], sys.argv[2], sys.argv[3:]
im = [cv2.imread(f"{tmp}/{n}.png") for n in names]
grid = np.vstack([np.hstack(im[0:2]), np.hstack(im[2:4])])
if grid.shape[1] > 1000:  # the 640x480 gripper views: half size keeps the file small
    grid = cv2.resize(grid, None, fx=0.5, fy=0.5, interpolation=cv2.INTER_AREA)
cv2.imwrite(out, grid, [cv2.IMWRITE_PNG_COMPRESSION, 9])
print(out, "from", ", ".join(names))
PY
