#!/usr/bin/env bash
# The main job on the shipped default (README.md): the shipped model on the shipped recorded
# views through the edge application's replay (dfgap-edge replay: the engine's graphs, the same
# loop and Modbus publishing as the service), which writes the predictions and overlays and
# prints the summary (frames, parts found, latency median / p99, AP50); the evaluator then writes
# the report and PR curves. DFGAP_MODEL names another model file (an int8 one, for instance).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
# The build's packages only, and only the two programs the job runs: the other tools and the tests
# are built, in the same configuration, by the test command (deploy/test.sh).
bash deploy/setup.sh dfgap-edge dfgap-eval

fixture=tests/fixtures/gripper  # four views of the shipped model's benchmark (wrist camera, 24 parts)
model=${DFGAP_MODEL:-model/weights/dfgap-edge-int8.dfgap}
out=${1:-out/main-job}
rm -rf "$out"
mkdir -p "$out"
build/app/edge/dfgap-edge replay --config deploy/main-job.toml --model "$model" \
  "$fixture/test-seen" "$fixture/test-unseen" --out "$out"
splits=(--gt "$fixture/test-seen" --gt "$fixture/test-unseen")
build/eval/dfgap-eval "${splits[@]}" --predictions "$out/predictions.jsonl" \
  --markdown "$out/report.md" --json "$out/report.json" --pr-curves "$out/pr-curves"
echo "main job: $model on $fixture -> $out (predictions.jsonl, report.md, report.json, pr-curves/, overlays/)"
