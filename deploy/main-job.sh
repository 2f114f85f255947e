#!/usr/bin/env bash
# The main job on the shipped default (README.md): the shipped model on the shipped recorded
# views. Until the edge application (int8 engine + replay) lands, the views go through the float
# reference pipeline (model/train, dfgap.predict); its predictions are scored by the evaluator
# and drawn over the views.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash deploy/setup.sh

fixture=tests/fixtures/tiny
model=${DFGAP_MODEL:-model/weights/dfgap-edge.dfgap}
out=${1:-out/main-job}
rm -rf "$out"
mkdir -p "$out/overlays"
PYTHONPATH=model/train /usr/bin/python3 -m dfgap.predict --model "$model" \
  --split "$fixture/test-seen" --split "$fixture/test-unseen" --out "$out/predictions.jsonl"
splits=(--gt "$fixture/test-seen" --gt "$fixture/test-unseen")
build/eval/dfgap-eval "${splits[@]}" --predictions "$out/predictions.jsonl" \
  --markdown "$out/report.md" --json "$out/report.json" --pr-curves "$out/pr-curves"
for split in test-seen test-unseen; do
  while read -r view; do
    build/eval/dfgap-viz --split "$fixture/$split" --view "$view" --predictions "$out/predictions.jsonl" \
      --out "$out/overlays/$view.png"
  done < "$fixture/$split/index.txt"
done
echo "main job: $model on $fixture -> $out (predictions.jsonl, report.md, report.json, pr-curves/, overlays/)"
