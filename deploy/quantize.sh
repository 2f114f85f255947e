#!/usr/bin/env bash
# The shipped int8 model from the shipped float model and the shipped calibration frames
# (docs/quantization.md): model/weights/dfgap-edge-int8.dfgap, its per-layer report in
# out/quantize/, and docs/quantization.md rewritten from this run. Deterministic: the same
# inputs give the same bytes.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash deploy/setup.sh

out=out/quantize
mkdir -p "$out"
build/quantize/dfgap-quantize --model model/weights/dfgap-edge.dfgap --calibration model/weights/calibration \
  --frames 16 --sqnr-frames 4 --method mse --min-sqnr-db 20 --threads 2 \
  --out model/weights/dfgap-edge-int8.dfgap --report "$out/report.json"
/usr/bin/python3 quantize/quantization_report.py --quantize "$out/report.json" \
  --command "bash deploy/quantize.sh" > "$out/quantization.md"
mv "$out/quantization.md" docs/quantization.md
echo "quantize: model/weights/dfgap-edge-int8.dfgap, docs/quantization.md"
