# Guest test (tests/hil/hil.sh app_gpio_trigger): `dfgap-edge run` in GPIO trigger mode on the
# real dependencies: vivid streaming 320x180 YUYV at 10 fps, the shipped int8 model, gpio-sim lines and
# mbpoll as the PLC. The sim side makes trigger edges on the input and reads the outputs the app
# drives. Checks: no frame goes through the model without a trigger while the camera streams; one
# frame (taken after the edge) per accepted rising edge; BUSY, READY and RESULT_VALID as in
# docs/modbus.md (latched results, acknowledged over Modbus); a falling edge, a trigger while
# busy and one while a result is latched process nothing (the last two counted as missed); the
# outputs go low when the service stops on SIGTERM. Prints HIL-MEASURE lines.
set -eu
. /hil/tests/lib/gpio_sim.sh
. /hil/tests/lib/modbus.sh
. /hil/tests/lib/edge_run.sh
edge_board
edge_config "" '[output]
results = "/tmp/results.jsonl"
[log]
level = "debug"'
dfgap-edge check-config /tmp/edge.toml

t0=$(ms)
edge_start
echo "HIL-MEASURE dfgap-edge start to READY $(( $(ms) - t0 )) ms (model loaded, camera streaming)"
grep "camera /dev/video0" /tmp/edge.log

# Whether a frame went through the model shows in the registers only once it is published (a
# frame takes some 15 s here): the count in the exit summary, which includes a frame still in the
# model at SIGTERM, is what proves that no frame ran without a trigger over the whole run.
echo "-- streaming, no trigger: nothing goes through the model"
sleep 1
expect $BUSY 0
expect $VALID 0
[ "$(mb_u32 22)" = 0 ] || { echo "frames processed without a trigger: $(mb_u32 22)"; exit 1; }
[ "$(mb_u32 32)" = 0 ]   # no result
[ "$(mb_u32 16)" = 0 ]   # no trigger

echo "-- a rising edge: one frame"
t_edge=$(ms)
pull $TRIGGER pull-up
wait_for $BUSY 1
t_busy=$(ms)
expect $READY 0
wait_for $VALID 1 $FRAME_MS
t_valid=$(ms)
expect $BUSY 0
expect $READY 0           # latched until the PLC acknowledges
expect $ERROR 0
[ "$(mb -r 11 -c 1)" = "11=0 " ]  # ERROR_CODE
echo "HIL-MEASURE gpio trigger edge -> busy $((t_busy - t_edge)) ms, -> result-valid $((t_valid - t_edge)) ms (one int8 frame under emulation)"
[ "$(mb_u32 16)" = 1 ]    # TRIGGER_ID
[ "$(mb_u32 32)" = 1 ]    # RESULT_ID
[ "$(mb_u32 34)" = 1 ]    # RESULT_TRIGGER_ID: this result answers trigger 1
[ "$(mb_u32 22)" = 1 ]    # FRAMES_PROCESSED
seq1=$(mb_u32 36)         # FRAME_SEQ
ack
wait_for $VALID 0
wait_for $READY 1

echo "-- the falling edge is no trigger (edge = rising)"
pull $TRIGGER pull-down
sleep 1
expect $BUSY 0
expect $READY 1
[ "$(mb_u32 16)" = 1 ]
[ "$(mb_u32 22)" = 1 ]

echo "-- a second rising edge: one frame, captured after the first; an edge while busy is missed"
pull $TRIGGER pull-up
wait_for $BUSY 1
pull $TRIGGER pull-down; sleep 0.3; pull $TRIGGER pull-up  # each level held past the 5 ms debounce
wait_for $VALID 1 $FRAME_MS
[ "$(mb_u32 16)" = 2 ]
[ "$(mb_u32 18)" = 1 ]    # MISSED_TRIGGERS
[ "$(mb_u32 32)" = 2 ]
[ "$(mb_u32 34)" = 2 ]
[ "$(mb_u32 22)" = 2 ]
seq2=$(mb_u32 36)
[ "$seq2" -gt "$seq1" ] || { echo "frame $seq2 after frame $seq1?"; exit 1; }
echo "frames taken: $seq1, $seq2"

echo "-- an edge while the result is latched is missed, and processes nothing"
pull $TRIGGER pull-down; sleep 0.3; pull $TRIGGER pull-up
sleep 1
expect $BUSY 0
expect $VALID 1
[ "$(mb_u32 18)" = 2 ]
[ "$(mb_u32 22)" = 2 ]
[ "$(mb_u32 16)" = 2 ]
status=$(mb -r 10 -c 1)
echo "status word: $status"  # 216: RESULT_VALID, MISSED_TRIGGER, TRIGGER_ENABLED, ONLINE; not READY
[ "$status" = "10=216 " ]
ack
wait_for $READY 1

echo "-- SIGTERM: exit 0, the outputs low"
kill -TERM "$edge"
rc=0
wait "$edge" || rc=$?
[ "$rc" = 0 ] || { echo "dfgap-edge exit $rc"; exit 1; }
expect $READY 0
expect $BUSY 0
expect $VALID 0
expect $ERROR 0
trap - EXIT
show_log
summary=$(grep "stopped by signal" /tmp/edge.log)
echo "$summary" | grep -q "frames 2 (captured [0-9]*, dropped [0-9]*, failed 0), parts [0-9]*, triggers 2 (timed out 0)"
captured=$(echo "$summary" | sed 's/.*captured \([0-9]*\).*/\1/')
echo "HIL-MEASURE camera frames captured over the run: $captured, through the model: 2"
[ "$captured" -ge 20 ] || { echo "the camera delivered only $captured frames"; exit 1; }
[ "$(wc -l < /tmp/results.jsonl)" = 2 ]
grep -q "\"frame-$seq1\"" /tmp/results.jsonl
grep -q "\"frame-$seq2\"" /tmp/results.jsonl
echo "app_gpio_trigger: all checks passed"
