# Guest test (tests/hil/hil.sh gpio_sim): dfgap-plc-demo drives GPIO lines of a gpio-sim chip.
# The sim side makes trigger edges (pull-up / pull-down on the input) and reads the outputs;
# mbpoll reads and acknowledges over Modbus TCP on the guest's loopback. Prints HIL-MEASURE lines.
set -eu
. /hil/tests/lib/gpio_sim.sh
make_sim_chip
. /hil/tests/lib/modbus.sh
start_demo() {
  hil/bin/dfgap-plc-demo --port 1502 --gpio-chip "$chip" --trigger-line dfgap-trigger --ready-line dfgap-ready \
    --busy-line dfgap-busy --valid-line dfgap-valid --error-line dfgap-error --trigger-enabled "$@" \
    > /tmp/demo.log 2>&1 &
  demo=$!
  limit=$(( $(ms) + 60000 ))
  until grep -q "online" /tmp/demo.log; do
    [ "$(ms)" -lt "$limit" ] || { cat /tmp/demo.log; return 1; }
  done
}
stop_demo() { kill "$demo"; wait "$demo" || true; cat /tmp/demo.log; }  # not in a pipeline: wait needs the parent shell
cd /

echo "-- level result-valid, trigger on a rising edge, 100 ms debounce"
pull $TRIGGER pull-down
# Processing takes 1.5 s, so BUSY lasts long enough to be seen and to miss a trigger in.
start_demo --process-ms 1500 --debounce-ms 100
grep "gpio on $chip" /tmp/demo.log
wait_for $READY 1
expect $VALID 0
expect $BUSY 0
t0=$(ms)
pull $TRIGGER pull-up
wait_for $BUSY 1
t_busy=$(ms)
expect $READY 0
wait_for $VALID 1
t_valid=$(ms)
expect $BUSY 0
echo "HIL-MEASURE gpio trigger edge -> busy $((t_busy - t0)) ms, -> result-valid $((t_valid - t0)) ms (1500 ms processing, 100 ms debounce)"
regs=$(mb -r 16 -c 2)
echo "trigger id words: $regs"
[ "$regs" = "16=0 17=1 " ]
regs=$(mb -r 32 -c 2)
[ "$regs" = "32=0 33=1 " ]  # result id 1
ack
wait_for $VALID 0
wait_for $READY 1
pull $TRIGGER pull-down
sleep 0.5
echo "-- contact bounce inside the debounce window: one trigger"
pull $TRIGGER pull-up; pull $TRIGGER pull-down; pull $TRIGGER pull-up; pull $TRIGGER pull-down; pull $TRIGGER pull-up
wait_for $VALID 1
[ "$(mb -r 16 -c 2)" = "16=0 17=2 " ]
ack
wait_for $VALID 0
pull $TRIGGER pull-down
sleep 0.5
echo "-- a trigger while busy is missed"
pull $TRIGGER pull-up
wait_for $BUSY 1
pull $TRIGGER pull-down; sleep 0.3; pull $TRIGGER pull-up; sleep 0.3  # each level held past the debounce
wait_for $VALID 1
[ "$(mb -r 18 -c 2)" = "18=0 19=1 " ]  # missed triggers
stop_demo
grep -q "gpio edges [0-9]*, triggers 4, accepted 3, missed 1" /tmp/demo.log
echo "-- released: the outputs fall back to the sim's pull"
pull $VALID pull-down
expect $VALID 0

echo "-- pulse result-valid, active-low outputs and trigger, no debounce"
pull $TRIGGER pull-up    # idle high: an active-low trigger
start_demo --process-ms 50 --debounce-ms 0 --trigger-active-low --outputs-active-low --valid-pulse-ms 1000 --no-latch
wait_for $READY 0        # active low: ready reads electrical 0
expect $VALID 1          # inactive
t0=$(ms)
pull $TRIGGER pull-down  # activation
wait_for $VALID 0
t_on=$(ms)
wait_for $VALID 1
t_off=$(ms)
echo "HIL-MEASURE gpio pulse: trigger -> result-valid $((t_on - t0)) ms, pulse width $((t_off - t_on)) ms (1000 ms configured)"
# Polling sees both edges late by up to one poll (100 ms and more on a loaded host): bounds, not
# a measurement. The line went back by itself, with no acknowledge: a pulse, not the level.
[ $((t_off - t_on)) -ge 500 ]
expect $READY 0          # not latched: ready again without an acknowledge
stop_demo
grep -q "triggers 1, accepted 1, missed 0, pulses 1" /tmp/demo.log
echo "gpio_sim: all checks passed"
