#!/usr/bin/env bash
# dfgap-viz on the fixture: the ground truth drawn directly and through --predictions (the
# evaluator's own ground-truth export) gives a PNG each; a predictions file without the view,
# or a missing one, exits 2 with a message naming the problem.
set -euo pipefail
eval_bin=$1 viz=$2 fixture=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
split=$fixture/test-seen
view=$(head -1 "$split/index.txt")
"$eval_bin" --gt "$split" --write-ground-truth "$tmp/gt.jsonl" >/dev/null
"$viz" --split "$split" --view "$view" --out "$tmp/gt.png" | grep -q "parts drawn"
"$viz" --split "$split" --view "$view" --predictions "$tmp/gt.jsonl" --out "$tmp/pred.png" | grep -q "parts drawn"
test -s "$tmp/gt.png" && test -s "$tmp/pred.png"
grep -v "\"$view\"" "$tmp/gt.jsonl" > "$tmp/other.jsonl"
set +e
msg=$("$viz" --split "$split" --view "$view" --predictions "$tmp/other.jsonl" --out "$tmp/x.png" 2>&1); rc=$?
set -e
[ "$rc" = 2 ] && grep -q "no prediction for view '$view'" <<<"$msg"
set +e
msg=$("$viz" --split "$split" --view "$view" --predictions "$tmp/missing.jsonl" --out "$tmp/x.png" 2>&1); rc=$?
set -e
[ "$rc" = 2 ] && grep -q "missing.jsonl" <<<"$msg"
echo "dfgap-viz: ground truth, predictions and bad input all as expected"
