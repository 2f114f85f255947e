# Guest test (tests/hil/hil.sh app_gpio_lost): the GPIO chip that carries the trigger input goes
# away under `dfgap-edge run` (gpio-sim's live set to 0, what unloading a GPIO expander's driver
# does). The service runs in GPIO trigger mode under dfgap-notify-watchdog (systemd's notify socket
# and WatchdogSec=). What docs/deployment.md asks: the loss is logged once, naming the line and the
# chip; the PLC sees ERROR_CODE 6 over Modbus, which is still served; the keep-alives stop, since no
# trigger can come any more, so the watchdog kills the service (systemd then restarts it) within
# one watchdog time and a few seconds. Prints HIL-MEASURE lines.
set -eu
. /hil/tests/lib/gpio_sim.sh
. /hil/tests/lib/modbus.sh
. /hil/tests/lib/edge_run.sh
WATCHDOG_S=10
edge_board
edge_config "latch_results = false"
edge_start_watched $WATCHDOG_S
[ "$(mb -r 11 -c 1)" = "11=0 " ] || { echo "ERROR_CODE $(mb -r 11 -c 1) before the chip went"; exit 1; }
# Keep-alives flow while the trigger input lives, though no trigger comes.
sleep $(( WATCHDOG_S / 2 ))
[ "$(grep -c "^[0-9]* WATCHDOG=1" /tmp/notify.log)" -ge 1 ] || { cat /tmp/notify.log; echo "no keep-alive before the loss"; exit 1; }

echo "-- the gpio-sim chip removed under the service"
t_gone=$(ms)
echo 0 > "$d/live"
limit=$(( t_gone + 20000 ))
until [ "$(mb -r 11 -c 1)" = "11=6 " ]; do
  [ "$(ms)" -lt "$limit" ] || { show_log; echo "ERROR_CODE $(mb -r 11 -c 1) 20 s after the chip went, expected 6"; exit 1; }
  sleep 0.1
done
t_error=$(ms)
echo "HIL-MEASURE gpio chip removed -> ERROR_CODE 6 over Modbus $((t_error - t_gone)) ms"
grep "gpio: trigger line" /tmp/edge.log
n=$(grep -c "gpio: trigger line 'dfgap-trigger' on $chip: .*error 6" /tmp/edge.log || true)
[ "$n" = 1 ] || { show_log; echo "the loss is logged $n times naming the line and the chip, expected once"; exit 1; }
beat=$(mb -r 12 -c 1)
sleep 1
[ "$(mb -r 12 -c 1)" != "$beat" ] || { echo "Modbus heartbeat stopped after the chip went"; exit 1; }

echo "-- the keep-alives stop: the watchdog ends the service"
limit=$(( t_gone + (WATCHDOG_S + 20) * 1000 ))
while kill -0 "$edge" 2>/dev/null; do
  [ "$(ms)" -lt "$limit" ] || { cat /tmp/notify.log; echo "still running $(( WATCHDOG_S + 20 )) s after the chip went"; exit 1; }
  sleep 0.2
done
rc=0
wait "$edge" || rc=$?
trap - EXIT
show_log
cat /tmp/notify.log | tail -5
fired=$(grep "WATCHDOG FIRED" /tmp/notify.log | awk '{ print $1 }' | head -1)
[ -n "$fired" ] || { echo "the service ended (exit $rc) without the watchdog firing"; exit 1; }
# The guest's uptime clock in both: notify.log's first column and ms().
echo "HIL-MEASURE gpio chip removed -> watchdog kill $((fired - t_gone)) ms (WatchdogSec $WATCHDOG_S s), exit $rc"
last_fed=$(awk '$2 ~ /^WATCHDOG=1/ { t = $1 } END { print t + 0 }' /tmp/notify.log)
# A check that began before the failure may still send its keep-alive: half a second of slack.
[ "$last_fed" -lt $((t_error + 500)) ] || { echo "a keep-alive at $last_fed ms, after ERROR_CODE 6 at $t_error ms"; exit 1; }
echo "app_gpio_lost: all checks passed"
