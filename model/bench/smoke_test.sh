#!/usr/bin/env bash
# ctest BenchToolOneFrame: dfgap-bench and the PyTorch peer for one frame on the shipped model,
# with OpenCV on a fresh export of its two graphs, and report.py's table from their figures, and
# parts_report.py's row for 3 live parts; every exit status 0 and every table well-formed
# (check_table.py). Times are not checked.
set -euo pipefail
bench=$1 out=$2
root=$(pwd)
model=$root/model/weights/dfgap-edge.dfgap
rm -rf "$out" && mkdir -p "$out"
py=/usr/bin/python3
$py model/bench/torch_peer.py frame --model "$model" --split tests/fixtures/gripper/test-unseen --out "$out/frame"
(cd model/train && $py -m dfgap.onnx_export --model "$model" --out "$out/onnx" \
   --graph seg_backbone_opencv --graph pose_vit > "$out/export.log" 2>&1) || { cat "$out/export.log"; exit 1; }
"$bench" --model "$model" --frame "$out/frame" --onnx "$out/onnx" --iterations 1 --warmup 0 \
  --json "$out/ours.json" | tee "$out/bench.txt"
$py model/bench/check_table.py "$out/bench.txt" \
  --stages backbone MPM "fuse + pyramid" "RPN + heads" "part masks" "pose ViT" "pose heads" --opencv backbone pose_vit
$py model/bench/torch_peer.py time --model "$model" --frame "$out/frame" --iterations 1 --warmup 0 \
  --json "$out/torch.json"
$py model/bench/report.py --ours "$out/ours.json" --peer "$out/torch.json" | tee "$out/report.md"
$py model/bench/check_table.py "$out/report.md" --report
# The many-parts row: the same frame with 3 live parts, one row with its ratio.
"$bench" --model "$model" --frame "$out/frame" --iterations 1 --warmup 0 --live-parts 3 --json "$out/parts.json" >/dev/null
$py model/bench/parts_report.py --one "$out/ours.json" --many "$out/parts.json" | tee "$out/parts.md"
grep -qE '^\| edge \| dfgap-edge.dfgap \| 1 \| 3 \|( [0-9.]+ \|){5}$' "$out/parts.md" ||
  { echo "parts_report.py: no well-formed row"; exit 1; }
if "$bench" --model "$model" --iterations 1 --live-parts 17 >/dev/null 2>"$out/too-many.err"; then
  echo "dfgap-bench took more live parts than planned"; exit 1
fi
grep -q "more than --pose-parts" "$out/too-many.err"
echo "smoke test passed"
