#!/usr/bin/env bash
# The application's latency per frame (from the frame's read to its published result: median and
# p99, as `dfgap-edge replay` prints them) at 0, 4 and 16 parts, on the shipped int8 model
# (docs/performance.md). Each run replays FRAMES copies of the fixture view with the most parts
# through the whole loop, its Modbus server on the loopback, no overlays written, paced at FPS
# (default 4): slower than a frame takes, so no frame waits behind another and the figure is the
# loop's own (unpaced, a replay queues frames, and their wait would be counted too).
#   0 parts:  model.score_threshold 1 (every detection dropped: the segmentation's whole cost, no
#             part's);
#   4, 16:    model.score_threshold 0.01 (every detection kept) and model.max_parts 4 and 16.
# Each run's line says how many parts were found, so a count short of FRAMES x parts shows.
#
#   bash deploy/replay-latency.sh [FRAMES (default 60)] [FPS (default 4)]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
frames=${1:-60}
fps=${2:-4}
[[ $frames =~ ^[1-9][0-9]*$ ]] || { echo "replay-latency: FRAMES must be a positive count, not '$frames'" >&2; exit 2; }
[[ $fps =~ ^[1-9][0-9]*$ ]] || { echo "replay-latency: FPS must be a positive whole rate, not '$fps'" >&2; exit 2; }
bash deploy/setup.sh dfgap-edge >/dev/null
edge=build/app/edge/dfgap-edge
model=${DFGAP_MODEL:-model/weights/dfgap-edge-int8.dfgap}
view=tests/fixtures/gripper/test-seen
busiest=Remote_200001_0_0  # 13 buttons, 640x480

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# split DIR IMAGE: FRAMES copies of IMAGE with the busiest view's other files (the replay reads a
# view whole: its camera, and annotations that are not scored here).
split() {
  mkdir -p "$1"/{rgb,metafile,bbox,depth,segmentation}
  : > "$1/index.txt"
  for i in $(seq -f '%04g' 0 $((frames - 1))); do
    cp "$2" "$1/rgb/latency_$i.png"
    for part in metafile/.json bbox/.json depth/.npz segmentation/.npz; do
      cp "$view/${part%/*}/$busiest${part#*/}" "$1/${part%/*}/latency_$i${part#*/}"
    done
    echo "latency_$i" >> "$1/index.txt"
  done
}
split "$work/busy" "$view/rgb/$busiest.png"

echo "| parts per frame | frames at $fps fps | parts found | latency median ms | latency p99 ms |"
echo "|---:|---:|---:|---:|---:|"
for parts in 0 4 16; do
  config=$work/config-$parts.toml
  cp deploy/main-job.toml "$config"
  printf '\n[camera]\npaced = true\nfps = %d\n' "$fps" >> "$config"
  if [ "$parts" = 0 ]; then
    printf '\n[model]\nscore_threshold = 1.0\n' >> "$config"
  else
    printf '\n[model]\nscore_threshold = 0.01\nmax_parts = %d\n' "$parts" >> "$config"
  fi
  line=$("$edge" replay --config "$config" --model "$model" --no-overlays --log-level warn "$work/busy" \
    --out "$work/out-$parts" | grep '^replay:')
  found=$(sed -E 's/.* ([0-9]+) parts found.*/\1/' <<<"$line")
  median=$(sed -E 's/.*latency median ([0-9.]+) ms.*/\1/' <<<"$line")
  p99=$(sed -E 's/.*p99 ([0-9.]+) ms.*/\1/' <<<"$line")
  echo "| $parts | $frames | $found | $median | $p99 |"
done
