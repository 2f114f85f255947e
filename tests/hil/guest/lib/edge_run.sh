# Sourced by the guest tests of `dfgap-edge run` (after gpio_sim.sh and modbus.sh): the board
# they share (vivid streaming, the gpio-sim chip with every line pulled down, the copied model),
# the service's configuration in GPIO trigger mode on those lines, and its start up to READY.

# How long a result may take after a trigger: one int8 frame under emulation took 10-36 s at load
# 6-10, and more than 60 s with the host's two cores loaded by sanitizer builds beside training.
FRAME_MS=240000

# Sets $model (the .dfgap file copied in with --data, under /hil/data) and $chip (make_sim_chip).
edge_board() {
  make_sim_chip
  modprobe vivid n_devs=1 node_types=0x1  # one capture node, /dev/video0, webcam input
  [ -c /dev/video0 ] || { echo "no /dev/video0 after modprobe vivid"; exit 1; }
  model=$(grep '\.dfgap$' /hil/copied | head -1)
  [ -f "$model" ] || { echo "no model file among the copied ones: $(cat /hil/copied)"; exit 1; }
  for line in $TRIGGER $READY $BUSY $VALID $ERROR; do pull "$line" pull-down; done
}

# /tmp/edge.toml: vivid at 320x180 YUYV 10 fps, GPIO triggers, the sim chip's lines. $1: more
# [modbus] keys, one a line; $2: more sections after [gpio].
edge_config() {
  cat > /tmp/edge.toml <<TOML
[model]
path = "$model"
[camera]
source = "v4l2:/dev/video0"
width = 320
height = 180
format = "YUYV"
fps = 10
[trigger]
mode = "gpio"
timeout_ms = 20000  # a frame at 10 fps comes long before; generous for a loaded emulator
[modbus]
port = $mb_port
write_allow = ["127.0.0.1"]  # mbpoll, the PLC here, on the guest's loopback
trigger_enabled_at_start = true
${1:-}
[gpio]
chip = "$chip"
trigger_line = "dfgap-trigger"
ready_line = "dfgap-ready"
busy_line = "dfgap-busy"
valid_line = "dfgap-valid"
error_line = "dfgap-error"
${2:-}
TOML
}

alive() { kill -0 "$edge" 2>/dev/null || { echo "dfgap-edge exited"; exit 1; }; }
show_log() { echo "---- dfgap-edge log"; cat /tmp/edge.log; echo "----"; }

# Runs the service on /tmp/edge.toml (its pid in $edge, its log in /tmp/edge.log, printed at
# exit) and waits until it is online and drives READY. $EDGE_WRAP, when set, is a command the
# service runs under (dfgap-notify-watchdog ... --). $1 = "no-ready": waits for online only.
edge_start() {
  ${EDGE_WRAP:-} dfgap-edge run -c /tmp/edge.toml > /tmp/edge.log 2>&1 &
  edge=$!
  trap show_log EXIT
  local limit=$(( $(ms) + 120000 ))
  until grep -q "online: trigger gpio" /tmp/edge.log; do
    alive
    [ "$(ms)" -lt "$limit" ] || { echo "dfgap-edge not online after 120 s"; exit 1; }
    sleep 0.2
  done
  [ "${1:-}" = no-ready ] || wait_for $READY 1
}

# edge_start under dfgap-notify-watchdog with WatchdogSec $1 (the notify socket and watchdog as
# systemd applies them; its log in /tmp/notify.log), then waits for READY=1 to the manager, which
# follows the first frame captured and may come after the READY line: the notifier's own thread sends it.
edge_start_watched() {
  EDGE_WRAP="dfgap-notify-watchdog --watchdog-s $1 --log /tmp/notify.log --"
  edge_start
  local limit=$(( $(ms) + 20000 ))
  until grep -q "READY=1" /tmp/notify.log; do
    [ "$(ms)" -lt "$limit" ] || { cat /tmp/notify.log; echo "no READY=1 to the manager"; exit 1; }
    sleep 0.2
  done
}
