#!/usr/bin/env bash
# The engine's benchmark against PyTorch, OpenCV DNN and ONNX Runtime on the same frame, at each
# thread count (docs/performance.md):
#
#   bash model/bench/run.sh [--threads "1 2"] [--iterations 20] [--rounds 4] [--paper] [--paper-iterations 3]
#                           [--write-docs]
#
# Builds dfgap-bench into build/, installs onnxruntime-node (pinned) under build/bench/ort with
# npm, exports the ONNX graphs and the frame into build/bench/<config>/ (again only when the model
# file is newer), runs every peer in turn (--rounds rounds of iterations / rounds frames each, 2
# warm-up frames per round) and prints the tables (build/bench/report.md). --paper adds the
# paper's sizes with random weights (build/bench/paper/paper-random.dfgap; about 5 more minutes
# on 2 cores). --write-docs puts the tables into docs/performance.md.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
threads="1 2" iterations=20 rounds=4 paper=0 paper_iterations=3 write_docs=0
while (($#)); do
  case $1 in
    --threads) threads=$2; shift 2 ;;
    --iterations) iterations=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --paper) paper=1; shift ;;
    --paper-iterations) paper_iterations=$2; shift 2 ;;
    --write-docs) write_docs=1; shift ;;
    *) echo "run.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
ORT_VERSION=1.30.0
py=/usr/bin/python3
out=$root/build/bench
mkdir -p "$out"
export PYTHONDONTWRITEBYTECODE=1 OMP_NUM_THREADS=1

# build/ in deploy/setup.sh's configuration (a different one would rebuild everything after it).
[ -f build/build.ninja ] || bash deploy/setup.sh dfgap-bench >/dev/null
ninja -C build -j2 dfgap-bench >/dev/null

ort=$out/ort
if [ "$(node -p "try{require('$ort/node_modules/onnxruntime-node/package.json').version}catch(e){''}")" != "$ORT_VERSION" ]; then
  echo "run.sh: npm install onnxruntime-node@$ORT_VERSION into $ort" >&2
  # skip: no CUDA provider download (the CPU provider is in the package)
  ONNXRUNTIME_NODE_INSTALL=skip npm install --silent --no-audit --no-fund --prefix "$ort" "onnxruntime-node@$ORT_VERSION" >&2
fi

machine="$(nproc --all)-core $(uname -m), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')"
busy=$(top -b -n 2 -d 1 -w 200 | awk '/^top -/ {n++} n == 2 && $1 ~ /^[0-9]+$/ && $9 + 0 > 15 && $12 != "top" {
  printf "%s%s (%.0f %% CPU)", sep, $12, $9; sep = ", "}')
started=$(date -u '+%Y-%m-%d %H:%M UTC')
report=$out/report.md
{
  echo "Measured $started on this project's machine ($machine; load average $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "at the start; over 15 % CPU then: ${busy:-nothing}) by \`bash model/bench/run.sh$([ $paper = 1 ] && echo ' --paper')\`."
  echo
} > "$report"

# config label, model file, timed frames in all, rounds, warm-up frames per round. The peers take
# turns round by round, so that the load of the machine's other jobs falls on every peer alike.
run_config() {
  local label=$1 model=$2 n=$3 rounds=$4 warm=$5 dir=$out/$1
  local per=$(( (n + rounds - 1) / rounds ))
  mkdir -p "$dir"
  # Made again when the model or the reference code that exports them changed; a failed export
  # leaves no manifest, so the next run tries again.
  if [ ! -f "$dir/onnx/manifest.json" ] || [ "$model" -nt "$dir/onnx/manifest.json" ] ||
     [ -n "$(find model/train/dfgap -name '*.py' -newer "$dir/onnx/manifest.json")" ]; then
    echo "run.sh: $label: exporting the ONNX graphs (minutes)" >&2
    (cd model/train && $py -m dfgap.onnx_export --model "$model" --out "$dir/onnx" >"$dir/export.log" 2>&1) ||
      { rm -f "$dir/onnx/manifest.json"; cat "$dir/export.log" >&2; exit 1; }
  fi
  if [ ! -f "$dir/frame/frame.json" ] || [ "$model" -nt "$dir/frame/frame.json" ] ||
     [ model/bench/torch_peer.py -nt "$dir/frame/frame.json" ]; then
    $py model/bench/torch_peer.py frame --model "$model" --split tests/fixtures/gripper/test-unseen --out "$dir/frame"
  fi
  for t in $threads; do
    local ours=() peers=()
    for r in $(seq "$rounds"); do
      echo "run.sh: $label, $t thread(s), round $r of $rounds: engine + OpenCV, PyTorch, ONNX Runtime" >&2
      build/model/bench/dfgap-bench --model "$model" --label "$label" --frame "$dir/frame" --onnx "$dir/onnx" \
        --threads "$t" --iterations "$per" --warmup "$warm" --json "$dir/ours-$t-$r.json" >"$dir/bench-$t-$r.txt"
      $py model/bench/torch_peer.py time --model "$model" --frame "$dir/frame" --threads "$t" --iterations "$per" \
        --warmup "$warm" --json "$dir/torch-$t-$r.json"
      NODE_PATH=$ort/node_modules node model/bench/ort_peer.js --onnx "$dir/onnx" --frame "$dir/frame" --threads "$t" \
        --iterations "$per" --warmup "$warm" --json "$dir/ort-$t-$r.json"
      ours+=(--ours "$dir/ours-$t-$r.json")
      peers+=(--peer "$dir/torch-$t-$r.json" --peer "$dir/ort-$t-$r.json")
    done
    $py model/bench/report.py "${ours[@]}" "${peers[@]}" >>"$report"
    echo >>"$report"
  done
}

run_config edge "$root/model/weights/dfgap-edge.dfgap" "$iterations" "$rounds" 2

# A frame with 16 live parts (each the frame's crop) against the segmentation plus 16 times one
# part's pose: what per-part work costs beyond the pose network itself. Ours only (no peer runs a
# batch of crops), float and int8.
parts_args=()
for model in dfgap-edge.dfgap dfgap-edge-int8.dfgap; do
  for t in $threads; do
    for n in 1 16; do
      build/model/bench/dfgap-bench --model "model/weights/$model" --label edge --frame "$out/edge/frame" \
        --threads "$t" --iterations "$iterations" --warmup 2 --live-parts "$n" --json "$out/parts-$model-$t-$n.json" >/dev/null
    done
    parts_args+=(--one "$out/parts-$model-$t-1.json" --many "$out/parts-$model-$t-16.json")
  done
done
{ echo "### edge config, 16 live parts"; echo; $py model/bench/parts_report.py "${parts_args[@]}"; echo; } >>"$report"
if [ $paper = 1 ]; then
  paper_model=$out/paper/paper-random.dfgap
  [ -f "$paper_model" ] || $py model/bench/random_model.py --out "$paper_model" --config paper
  run_config paper "$paper_model" "$paper_iterations" 1 1
fi
cat "$report"
if [ $write_docs = 1 ]; then
  $py model/bench/report.py --splice "$report" --into docs/performance.md
  echo "run.sh: wrote docs/performance.md" >&2
fi
