#!/usr/bin/env bash
# The main job on the shipped default (README.md). Until the edge application lands, the job is
# the benchmark loop the application will feed: the shipped fixture's test views go through the
# evaluator (ground truth as predictions) into tables, PR curves and overlay PNGs under out/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash deploy/setup.sh

fixture=tests/fixtures/tiny
out=${1:-out/main-job}
rm -rf "$out"
mkdir -p "$out/overlays"
splits=(--gt "$fixture/test-seen" --gt "$fixture/test-unseen")
build/eval/dfgap-eval "${splits[@]}" --write-ground-truth "$out/predictions.jsonl"
build/eval/dfgap-eval "${splits[@]}" --predictions "$out/predictions.jsonl" \
  --markdown "$out/report.md" --json "$out/report.json" --pr-curves "$out/pr-curves"
for split in test-seen test-unseen; do
  while read -r view; do
    build/eval/dfgap-viz --split "$fixture/$split" --view "$view" --out "$out/overlays/$view.png"
  done < "$fixture/$split/index.txt"
done
echo "main job: results in $out (report.md, report.json, pr-curves/, overlays/)"
