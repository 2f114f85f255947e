#!/bin/sh
# A gpio-sim chip made through configfs at boot (dfgap-boot-gpio-sim.service, test image only):
# the board's GPIO lines under the names the PLC tests and the configuration use
# (tests/hil/guest/gpio_sim.sh, docs/modbus.md), labelled "dfgap" so a config can name the chip.
set -eu
cfg=/sys/kernel/config
d=$cfg/gpio-sim/dfgap
[ -d "$cfg/gpio-sim" ] || { echo "gpio-sim: no $cfg/gpio-sim (module not loaded?)"; exit 1; }
mkdir -p "$d/bank0"
echo 8 > "$d/bank0/num_lines"
echo dfgap > "$d/bank0/label"
i=0
for name in dfgap-trigger dfgap-ready dfgap-busy dfgap-valid dfgap-error; do
  mkdir -p "$d/bank0/line$i"
  echo "$name" > "$d/bank0/line$i/name"
  i=$((i + 1))
done
echo 1 > "$d/live"
echo "gpio-sim: $(cat "$d/bank0/chip_name") live with lines dfgap-trigger ... dfgap-error"
