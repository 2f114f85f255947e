#!/usr/bin/env bash
# dfgap-viz on the fixture: the ground truth drawn directly and through --predictions (the
# evaluator's own ground-truth export) gives a PNG each; a predictions file without the view,
# or a missing one, exits 2 with a message naming the problem.
# Every check is its own command (or `fail`s explicitly): under set -e the first command of an
# `A && B` list may fail without ending the script.
set -euo pipefail
eval_bin=$1 viz=$2 fixture=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() {
  echo "viz_cli_test: $*" >&2
  exit 1
}
# Output captured first, then matched: grep -q on a pipe may close it before viz is done writing.
expect_output() {
  local pattern=$1 out
  shift
  out=$("$@") || fail "exit $? from: $*"
  grep -q -- "$pattern" <<<"$out" || fail "no '$pattern' in the output of: $* (got: $out)"
}
# The command must exit with `rc` and say `pattern` on stdout or stderr.
expect_refusal() {
  local rc=$1 pattern=$2 out got=0
  shift 2
  out=$("$@" 2>&1) || got=$?
  [ "$got" = "$rc" ] || fail "exit $got, expected $rc, from: $* (said: $out)"
  grep -q -- "$pattern" <<<"$out" || fail "no '$pattern' from: $* (said: $out)"
}
split=$fixture/test-seen
view=$(head -1 "$split/index.txt")
"$eval_bin" --gt "$split" --write-ground-truth "$tmp/gt.jsonl" >/dev/null
expect_output "parts drawn" "$viz" --split "$split" --view "$view" --out "$tmp/gt.png"
expect_output "parts drawn" "$viz" --split "$split" --view "$view" --predictions "$tmp/gt.jsonl" --out "$tmp/pred.png"
[ -s "$tmp/gt.png" ] || fail "$tmp/gt.png is missing or empty"
[ -s "$tmp/pred.png" ] || fail "$tmp/pred.png is missing or empty"
grep -v "\"$view\"" "$tmp/gt.jsonl" > "$tmp/other.jsonl"
expect_refusal 2 "no prediction for view '$view'" \
  "$viz" --split "$split" --view "$view" --predictions "$tmp/other.jsonl" --out "$tmp/x.png"
expect_refusal 2 "missing.jsonl" \
  "$viz" --split "$split" --view "$view" --predictions "$tmp/missing.jsonl" --out "$tmp/x.png"
echo "dfgap-viz: ground truth, predictions and bad input all as expected"
