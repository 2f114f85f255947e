# Sourced by guest tests: a gpio-sim chip with the PLC's five lines, the sim side's view of them,
# and waits on the guest's clock. After `make_sim_chip`: $chip (the chip's name for the app),
# TRIGGER READY BUSY VALID ERROR (line offsets named dfgap-trigger, -ready, -busy, -valid, -error).
# The sim side drives an input by its pull and reads an output's level (../../shared/design/hil.md).

make_sim_chip() {
  modprobe gpio-sim  # and what it needs: configfs, irq_sim
  cfg=/sys/kernel/config
  mount -t configfs none "$cfg"
  d=$cfg/gpio-sim/dfgap
  mkdir "$d" "$d/bank0"
  echo 8 > "$d/bank0/num_lines"
  i=0
  for name in dfgap-trigger dfgap-ready dfgap-busy dfgap-valid dfgap-error; do
    mkdir "$d/bank0/line$i"
    echo "$name" > "$d/bank0/line$i/name"
    i=$((i + 1))
  done
  echo 1 > "$d/live"
  chip=$(cat "$d/bank0/chip_name")
  sim=/sys/devices/platform/$(cat "$d/dev_name")/$chip
  TRIGGER=0 READY=1 BUSY=2 VALID=3 ERROR=4
}

pull() { echo "$2" > "$sim/sim_gpio$1/pull"; }
value() { cat "$sim/sim_gpio$1/value"; }
ms() { awk '{ printf "%d", $1 * 1000 }' /proc/uptime; }
# wait_for LINE VALUE [TIMEOUT_MS]: until the output reads VALUE; fails the test otherwise. The
# timeouts are generous: under emulation on a loaded host, a poll of a line can take 100 ms.
wait_for() {
  limit=$(( $(ms) + ${3:-30000} ))
  while [ "$(value "$1")" != "$2" ]; do
    [ "$(ms)" -lt "$limit" ] || { echo "line $1 did not become $2"; return 1; }
  done
}
expect() { [ "$(value "$1")" = "$2" ] || { echo "line $1 is $(value "$1"), expected $2"; return 1; }; }
