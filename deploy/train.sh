#!/usr/bin/env bash
# Trains the product's model (config "gripper", model/train/dfgap/config.py) on the gripper
# benchmark, resuming from the run state committed under model/weights/run-state/, or from
# ~/.cache/dfgap/runs when that is further along. Every process of a work session ends with it,
# and a new machine has only what is committed: `run` is the one command that goes on anywhere.
#
#   deploy/train.sh run     make what is missing (build, benchmark, pose windows), restore, and
#                           train both stages side by side, the cores shared among the stages not
#                           yet finished, until the schedules end or SIGINT / SIGTERM (each stage
#                           checkpoints on the way out)
#   deploy/train.sh save    pack both runs into model/weights/run-state/ (commit them), with their
#                           logs and validation curves under docs/results/training/
#   deploy/train.sh curves  score the snapshots not yet scored on 100 val views, draw the curves
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
py=/usr/bin/python3
runs=${DFGAP_RUNS:-$HOME/.cache/dfgap/runs}
data=$root/data/gapart-synth-gripper
packed=$root/model/weights/run-state
results=$root/docs/results/training
stages=(seg pose)

# The shipped schedule. A resumed run keeps the configuration stored in its checkpoint.
snapshots() { for i in $(seq 1000 1000 "$1"); do printf -- '--snapshot-at %d ' "$i"; done; }
seg_iterations=20000 pose_iterations=30000
seg_args=(--stage seg --config gripper --iterations $seg_iterations
  --set train.lr=0.0005 --set train.balance_power=1.0 --set train.checkpoint_every=100)
pose_args=(--stage pose --config gripper --iterations $pose_iterations
  --set train.batch=32 --set train.checkpoint_every=200)
# bfloat16 autocast where the CPU has bfloat16 instructions (there, dfgap.autocast_bench: pose
# 0.38x and seg 0.73x the float32 step time at the same loss); elsewhere it would be emulated
autocast=off
grep -qwE 'avx512_bf16|amx_bf16' /proc/cpuinfo && autocast=bf16
seg_args+=(--autocast "$autocast")
pose_args+=(--autocast "$autocast")

ensure_tools() {
  if [ ! -x build/dataset/synth/dfgap-synth ] || [ ! -x build/eval/dfgap-eval ]; then
    bash deploy/setup.sh --all --packages-only
    bash deploy/setup.sh dfgap-synth dfgap-eval
  fi
}

ensure_data() {
  if [ ! -f "$data/test-unseen/index.txt" ]; then
    build/dataset/synth/dfgap-synth generate --camera gripper --out "$data"
  fi
  if [ ! -f "$data/train/pose_windows.npz" ]; then
    (cd model/train && $py -m dfgap.pose_data cache --split "$data/train" --config gripper)
  fi
}

restore() {
  local s
  for s in "${stages[@]}"; do
    if [ -f "$packed/$s-gripper.pt" ]; then
      (cd model/train && $py -m dfgap.runstate restore --packed "$packed/$s-gripper.pt" --run "$runs/$s-gripper")
    fi
  done
}

# The autogroup of PID (its session) at nice 19, where the kernel has autogroups.
lowest_priority() {
  sleep 0.2  # setsid has made the session
  if [ -w "/proc/$1/autogroup" ]; then echo 19 > "/proc/$1/autogroup" || true; fi
}

# The last iteration a stage's run has logged (0 before its first).
logged() {
  local log=$runs/$1-gripper/log.csv last=0
  [ -f "$log" ] && last=$(tail -1 "$log" | cut -d, -f1)
  [[ $last =~ ^[0-9]+$ ]] && echo "$last" || echo 0
}

run() {
  ensure_tools
  ensure_data
  restore
  mkdir -p "$runs"
  # The cores shared by the stages still to train: a finished stage's trainer only checks and exits.
  local left=0
  (($(logged seg) < seg_iterations)) && left=$((left + 1))
  (($(logged pose) < pose_iterations)) && left=$((left + 1))
  local threads=$(($(nproc) / (left > 0 ? left : 1)))
  ((threads >= 1)) || threads=1
  seg_args+=(--threads "$threads")
  pose_args+=(--threads "$threads")
  cd model/train
  # Each trainer in a session of its own at the lowest priority: with the kernel's autogroups
  # (Debian's default) nice alone weighs only within a session, so a trainer started from a shell
  # took a full core from builds and tests started from another one.
  setsid nice -n 19 $py -m dfgap.train "${seg_args[@]}" $(snapshots $seg_iterations) --train "$data/train" \
    --out "$runs/seg-gripper" --quiet >>"$runs/seg-gripper.out" 2>&1 &
  local seg=$!
  setsid nice -n 19 $py -m dfgap.train "${pose_args[@]}" $(snapshots $pose_iterations) --train "$data/train" \
    --out "$runs/pose-gripper" --quiet >>"$runs/pose-gripper.out" 2>&1 &
  local pose=$!
  lowest_priority $seg
  lowest_priority $pose
  # only the trainers' main processes: a signal to their data-loading workers would end them early
  trap 'kill -TERM $seg $pose 2>/dev/null || true' INT TERM
  echo "train: seg pid $seg, pose pid $pose; logs $runs/{seg,pose}-gripper.out"
  local rc=0
  wait $seg || rc=$?
  wait $pose || rc=$?
  return $rc
}

curves() {
  ensure_tools
  mkdir -p "$results"
  local s
  for s in "${stages[@]}"; do
    [ -d "$runs/$s-gripper" ] || continue
    (cd model/train && nice -n 10 $py -m dfgap.curve --run "$runs/$s-gripper" --val "$data/val" --views 100 \
      --csv "$results/$s-gripper-val.csv" --png "$results/$s-gripper-val.png")
  done
}

save() {
  mkdir -p "$packed" "$results"
  local s
  for s in "${stages[@]}"; do
    [ -f "$runs/$s-gripper/checkpoint.pt" ] || continue
    (cd model/train && $py -m dfgap.runstate pack --run "$runs/$s-gripper" --out "$packed/$s-gripper.pt")
    cp "$runs/$s-gripper/log.csv" "$results/$s-gripper-log.csv"
  done
}

case "${1:-run}" in
  run) run ;;
  save) save ;;
  curves) curves ;;
  *) echo "usage: deploy/train.sh [run|save|curves]" >&2; exit 2 ;;
esac
