#!/usr/bin/env bash
# The shipped int8 model from the shipped float model and the shipped calibration frames
# (docs/quantization.md): model/weights/dfgap-edge-int8.dfgap, its per-layer report in
# out/quantize/, and docs/quantization.md rewritten from this run. Deterministic: the same
# inputs give the same bytes.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
# --all: the report is written by /usr/bin/python3, which comes only with the tests' packages.
bash deploy/setup.sh --all

out=out/quantize
mkdir -p "$out"
build/quantize/dfgap-quantize --model model/weights/dfgap-edge.dfgap --calibration model/weights/calibration \
  --frames 16 --sqnr-frames 4 --method mse --min-sqnr-db 20 --threads 2 \
  --out model/weights/dfgap-edge-int8.dfgap --report "$out/report.json"

# Float and int8 side by side through the application's replay, scored by the evaluator: the
# gripper benchmark's test splits (the benchmark the model is trained on; generated here if
# missing), every view (DFGAP_EVAL_EVERY=N: every Nth), with the application's own settings
# (score threshold 0.05, 16 parts a frame): what the unit reports.
data=${DFGAP_DATA:-data/gapart-synth-gripper}
every=${DFGAP_EVAL_EVERY:-1}
[ -f "$data/test-unseen/index.txt" ] ||
  build/dataset/synth/dfgap-synth generate --camera gripper --out "$data" --splits test-seen test-unseen
splits=()
for split in test-seen test-unseen; do
  sub="$out/views/$split"
  rm -rf "$sub" && mkdir -p "$sub"
  awk -v every="$every" '(NR - 1) % every == 0' "$data/$split/index.txt" > "$sub/index.txt"
  src=$(realpath "$data/$split")
  for d in rgb depth segmentation metafile bbox; do mkdir -p "$sub/$d"; done
  while read -r v; do  # the chosen views' files, linked (the readers list a split's folders)
    ln -s "$src/rgb/$v.png" "$sub/rgb/" && ln -s "$src/depth/$v.npz" "$sub/depth/"
    ln -s "$src/segmentation/$v.npz" "$sub/segmentation/"
    ln -s "$src/metafile/$v.json" "$sub/metafile/" && ln -s "$src/bbox/$v.json" "$sub/bbox/"
  done < "$sub/index.txt"
  splits+=("$sub")
done
printf '[log]\nlevel = "warn"\n' > "$out/eval.toml"
for kind in float int8; do
  model=model/weights/dfgap-edge.dfgap
  [ "$kind" = int8 ] && model=model/weights/dfgap-edge-int8.dfgap
  rm -rf "$out/$kind"
  build/app/edge/dfgap-edge replay --config "$out/eval.toml" --model "$model" --no-overlays --no-modbus \
    "${splits[@]}" --out "$out/$kind"
  build/eval/dfgap-eval --gt "${splits[0]}" --gt "${splits[1]}" --predictions "$out/$kind/predictions.jsonl" \
    --json "$out/$kind/report.json" --markdown "$out/$kind/report.md"
done
/usr/bin/python3 quantize/quantization_report.py --quantize "$out/report.json" \
  --float-eval "$out/float/report.json" --int8-eval "$out/int8/report.json" \
  --command "bash deploy/quantize.sh" --every "$every" > "$out/quantization.md"
mv "$out/quantization.md" docs/quantization.md
echo "quantize: model/weights/dfgap-edge-int8.dfgap, docs/quantization.md"
