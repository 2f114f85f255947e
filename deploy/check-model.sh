#!/usr/bin/env bash
# The C++ engine's parity tests (segmentation, detection, pose against PyTorch) on a candidate
# model file before it replaces model/weights/dfgap-edge.dfgap: writes the candidate's golden
# tensors with dfgap.golden, then runs the graph test binaries of build/ with it.
#   deploy/check-model.sh MODEL.dfgap
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
model=$(realpath "${1:?usage: deploy/check-model.sh MODEL.dfgap}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$root/model/train" && OMP_NUM_THREADS=1 /usr/bin/python3 -m dfgap.golden --model "$model" \
  --split "$root/tests/fixtures/tiny/test-seen" --views 1 --parts 2 --other-parts 1 --score-threshold 0.01 \
  --out "$work")
export DFGAP_CANDIDATE_MODEL=$model DFGAP_CANDIDATE_GOLDEN=$work/golden.dfgm DFGAP_SOURCE_DIR=$root
cd "$root"  # where ctest runs them
rc=0
for t in engine_graph_test engine_graph_detection_test engine_graph_pose_test; do
  "build/model/engine/graph/$t" --gtest_brief=1 || rc=1
done
exit $rc
