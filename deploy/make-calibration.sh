#!/usr/bin/env bash
# Remakes the shipped calibration frames, model/weights/calibration/, from a benchmark split: N
# evenly spaced views (every len/N-th, from the first) with the annotations the pose stage's
# calibration crops from (rgb, segmentation, metafile, bbox; no depth). The views come from val,
# never from a test split. Deterministic: the same split gives the same files.
#   deploy/make-calibration.sh [SPLIT (data/gapart-synth-gripper/val)] [N (16)]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
split=$(realpath "${1:-$root/data/gapart-synth-gripper/val}")
n=${2:-16}
[ -f "$split/index.txt" ] || { echo "make-calibration: no index.txt in $split" >&2; exit 1; }
total=$(wc -l < "$split/index.txt")
((n >= 1 && n <= total)) || { echo "make-calibration: $n views asked, the split has $total" >&2; exit 1; }
out=$root/model/weights/calibration
rm -rf "$out" && mkdir -p "$out"/{rgb,segmentation,metafile,bbox}
awk -v step=$((total / n)) -v n="$n" '(NR - 1) % step == 0 && c < n { print; c++ }' "$split/index.txt" > "$out/index.txt"
while read -r v; do
  cp "$split/rgb/$v.png" "$out/rgb/"
  cp "$split/segmentation/$v.npz" "$out/segmentation/"
  cp "$split/metafile/$v.json" "$out/metafile/"
  cp "$split/bbox/$v.json" "$out/bbox/"
done < "$out/index.txt"
echo "make-calibration: $(wc -l < "$out/index.txt") views of $split in $out ($(du -sh "$out" | cut -f1))"
