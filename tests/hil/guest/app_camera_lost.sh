# Guest test (tests/hil/hil.sh app_camera_lost): the camera goes away under `dfgap-edge run` and
# comes back. vivid streams 320x180 YUYV into the service (GPIO trigger mode, so that the model
# runs only when asked: the camera streams all along), which runs under dfgap-notify-watchdog
# (the notify socket and WatchdogSec= of systemd, which the guest does not have); then the driver
# is unbound (what a USB disconnect does) for longer than twice the watchdog time. What
# docs/application.md, docs/modbus.md and docs/deployment.md ask: the same process keeps running,
# serving Modbus and feeding the watchdog (it guards the loop, not the camera), logs the loss
# naming the camera, shows it to the PLC (ERROR_CODE 1, ERROR and the error line up, ONLINE and
# READY down, a trigger refused and counted as missed); the PLC's CLEAR_ERROR does not hide a
# camera still gone; when the driver is bound again the same process reopens it, clears the
# error, is READY again and a trigger gives a frame. Then SIGTERM: exit 0. Then the same with the
# camera missing from the start: READY=1 to the manager, Modbus served with error 1, keep-alives,
# and frames once it is bound. Prints HIL-MEASURE lines.
set -eu
. /hil/tests/lib/gpio_sim.sh
. /hil/tests/lib/modbus.sh
. /hil/tests/lib/edge_run.sh
# One int8 frame under emulation takes 11 s on a quiet host and 22 s on a loaded one, and the
# watchdog guards the frame loop: a watchdog shorter than a frame restarts the service inside it
# (10 s did). On a board a frame takes a fraction of a second against the unit's WatchdogSec=30.
WATCHDOG_S=60
edge_board
edge_config "latch_results = false"
edge_start_watched $WATCHDOG_S
expect $ERROR 0
online=128 missed=16 error=32
status() { mb -r 10 -c 1 | sed 's/^10=//; s/ $//'; }
[ $(( $(status) & online )) != 0 ]

echo "-- vivid unbound while streaming"
t_gone=$(ms)
echo vivid.0 > /sys/bus/platform/drivers/vivid/unbind
wait_for $ERROR 1
t_error=$(ms)
expect $READY 0
alive
echo "HIL-MEASURE camera unbound -> error line $((t_error - t_gone)) ms"
grep "lost" /tmp/edge.log
grep -q "error camera: /dev/video0.*vivid.* lost" /tmp/edge.log || { echo "the loss is not logged naming the camera"; exit 1; }
[ "$(mb -r 11 -c 1)" = "11=1 " ]  # ERROR_CODE 1: camera lost
st=$(status)
echo "status word: $st"
[ $((st & online)) = 0 ] || { echo "ONLINE with the camera gone"; exit 1; }
[ $((st & error)) != 0 ]
beat=$(mb -r 12 -c 1)
sleep 1
[ "$(mb -r 12 -c 1)" != "$beat" ] || { echo "heartbeat stopped"; exit 1; }  # the service is alive

echo "-- a trigger while the camera is gone: refused, counted, no frame"
pull $TRIGGER pull-up
sleep 1
expect $BUSY 0
[ "$(mb_u32 16)" = 0 ]    # TRIGGER_ID: none accepted
[ "$(mb_u32 18)" = 1 ]    # MISSED_TRIGGERS
[ "$(mb_u32 22)" = 0 ]    # FRAMES_PROCESSED
pull $TRIGGER pull-down

echo "-- CLEAR_ERROR while still gone: the error comes back"
mb_write 9; mb_write 1    # CLEAR_ERROR up with TRIGGER_ENABLE, then down
limit=$(( $(ms) + 10000 ))
until st=$(status); [ $((st & missed)) = 0 ] && [ "$(mb -r 11 -c 1)" = "11=1 " ]; do
  [ "$(ms)" -lt "$limit" ] || { echo "after CLEAR_ERROR: status $st, $(mb -r 11 -c 1)"; exit 1; }
  sleep 0.2
done
expect $ERROR 1
expect $READY 0

echo "-- still gone for longer than twice the watchdog time ($WATCHDOG_S s): Modbus answers, no restart"
polls=0
until [ "$(ms)" -ge $(( t_gone + 2 * WATCHDOG_S * 1000 + 5000 )) ]; do
  beat=$(mb -r 12 -c 1)
  [ -n "$beat" ] || { echo "Modbus did not answer while the camera was gone"; exit 1; }
  polls=$((polls + 1))
  sleep 1
  [ "$(mb -r 12 -c 1)" != "$beat" ] || { echo "heartbeat stopped"; exit 1; }
  alive
done
if grep "WATCHDOG FIRED" /tmp/notify.log; then echo "the watchdog fired while the camera was gone"; exit 1; fi
fed=$(awk -v from="$t_gone" '$1 >= from && $2 ~ /^WATCHDOG=1/' /tmp/notify.log | wc -l)
echo "HIL-MEASURE camera gone $(( $(ms) - t_gone )) ms: $polls Modbus polls answered, $fed watchdog keep-alives, same pid"
[ "$fed" -ge 3 ] || { cat /tmp/notify.log; echo "the keep-alives stopped while the camera was gone"; exit 1; }
grep "serving without a camera (lost, reopening it)" /tmp/notify.log | tail -1

echo "-- vivid bound again: the same process reopens it"
t_back=$(ms)
echo vivid.0 > /sys/bus/platform/drivers/vivid/bind
wait_for $ERROR 0 60000
wait_for $READY 1
t_ready=$(ms)
echo "HIL-MEASURE camera bound again -> error cleared and READY $((t_ready - t_back)) ms"
[ "$(mb -r 11 -c 1)" = "11=0 " ]
[ $(( $(status) & online )) != 0 ]
grep -q "camera: /dev/video0.* back; online" /tmp/edge.log

echo "-- a trigger after the return: one frame"
t_edge=$(ms)
pull $TRIGGER pull-up
wait_for $BUSY 1
wait_for $VALID 1 $FRAME_MS
echo "HIL-MEASURE trigger -> result-valid $(( $(ms) - t_edge )) ms after the camera's return"
[ "$(mb_u32 16)" = 1 ]
[ "$(mb_u32 34)" = 1 ]    # RESULT_TRIGGER_ID
[ "$(mb_u32 22)" = 1 ]

kill -TERM "$edge"
rc=0
wait "$edge" || rc=$?
[ "$rc" = 0 ] || { echo "dfgap-edge exit $rc"; exit 1; }
expect $READY 0
expect $ERROR 0
trap - EXIT
show_log
grep -q "stopped by signal: frames 1 (captured [0-9]*, dropped [0-9]*, failed 0), parts [0-9]*, triggers 1 (timed out 0)" /tmp/edge.log
tail -1 /tmp/notify.log
grep -q "END: .* watchdog fired 0" /tmp/notify.log || { cat /tmp/notify.log; exit 1; }

echo "-- a start with the camera missing: served and waited for, not refused"
pull $TRIGGER pull-down
echo vivid.0 > /sys/bus/platform/drivers/vivid/unbind
[ ! -e /dev/video0 ] || { echo "/dev/video0 still there after unbind"; exit 1; }
t_start=$(ms)
edge_start no-ready
limit=$(( $(ms) + 60000 ))
until grep -q "READY=1" /tmp/notify.log; do
  alive
  [ "$(ms)" -lt "$limit" ] || { cat /tmp/notify.log; echo "no READY=1 without a camera"; exit 1; }
  sleep 0.2
done
grep "READY=1" /tmp/notify.log
grep -q "not there" /tmp/edge.log || { echo "the missing camera is not logged"; exit 1; }
[ "$(mb -r 11 -c 1)" = "11=1 " ] || { echo "ERROR_CODE $(mb -r 11 -c 1) without a camera"; exit 1; }
[ $(( $(status) & online )) = 0 ] || { echo "ONLINE without a camera"; exit 1; }
wait_for $ERROR 1
expect $READY 0
until [ "$(ms)" -ge $(( t_start + 2 * WATCHDOG_S * 1000 + 2000 )) ]; do
  beat=$(mb -r 12 -c 1)
  sleep 1
  [ "$(mb -r 12 -c 1)" != "$beat" ] || { echo "heartbeat stopped"; exit 1; }
  alive
done
if grep "WATCHDOG FIRED" /tmp/notify.log; then echo "the watchdog fired while the camera was missing"; exit 1; fi
fed=$(grep -c "^[0-9]* WATCHDOG=1" /tmp/notify.log || true)
echo "HIL-MEASURE started without a camera: $fed keep-alives in $(( $(ms) - t_start )) ms, error 1, not online"
[ "$fed" -ge 2 ] || { cat /tmp/notify.log; echo "no keep-alives without a camera"; exit 1; }
t_back=$(ms)
echo vivid.0 > /sys/bus/platform/drivers/vivid/bind
wait_for $ERROR 0 60000
wait_for $READY 1
echo "HIL-MEASURE camera bound after a start without it -> error cleared and READY $(( $(ms) - t_back )) ms"
[ "$(mb -r 11 -c 1)" = "11=0 " ]
[ $(( $(status) & online )) != 0 ]
pull $TRIGGER pull-up
wait_for $BUSY 1
wait_for $VALID 1 $FRAME_MS
[ "$(mb_u32 22)" = 1 ]    # FRAMES_PROCESSED: the frame came
kill -TERM "$edge"
rc=0
wait "$edge" || rc=$?
[ "$rc" = 0 ] || { echo "dfgap-edge exit $rc"; exit 1; }
trap - EXIT
show_log
tail -1 /tmp/notify.log
grep -q "END: .* watchdog fired 0" /tmp/notify.log || { cat /tmp/notify.log; exit 1; }
echo "app_camera_lost: all checks passed"
