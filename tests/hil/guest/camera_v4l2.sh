# Guest test (tests/hil/hil.sh camera_v4l2): the V4L2 source on Debian's vivid. Formats, sizes,
# sequence, timestamps and colour bars in YUYV and NV12 at 640x480; the frame rate; the
# latest-frame policy under a slow consumer; a recording captured and replayed; and an unplug
# while streaming (the driver unbound and the module removed, then loaded again) recovered in
# the same process. dfgap-camera-check does the checks and prints HIL-MEASURE lines.
set -eu
vivid_params="n_devs=1 node_types=0x1"  # one capture node, /dev/video0, webcam input
modprobe vivid $vivid_params
dev=/dev/video0
[ -c "$dev" ] || { echo "no $dev after modprobe vivid"; exit 1; }
ms() { awk '{ printf "%d", $1 * 1000 }' /proc/uptime; }
cd /tmp
dfgap-camera list

# vivid's webcam input offers 640x480 at up to 25 fps and 30 fps at 640x360 and below
# (drivers/media/test-drivers/vivid/vivid-vid-cap.c: webcam_intervals): 640x480 runs at the
# rate it accepts for 30, and the rate itself is checked at 640x360.
echo "-- YUYV 640x480"
dfgap-camera-check stream --device "$dev" --format YUYV --size 640x480 --fps 30 --frames 30 --expect-fps 25
echo "-- NV12 640x480"
dfgap-camera-check stream --device "$dev" --format NV12 --size 640x480 --fps 30 --frames 30
echo "-- YUYV 640x360 at 30 fps"
dfgap-camera-check stream --device "$dev" --format YUYV --size 640x360 --fps 30 --frames 30 --expect-fps 30

echo "-- UYVY and RGB24 640x480"
dfgap-camera-check stream --device "$dev" --format UYVY --size 640x480 --fps 30 --frames 10
dfgap-camera-check stream --device "$dev" --format RGB24 --size 640x480 --fps 30 --frames 10
echo "-- opened through a /dev/v4l/by-id/ link (there is no udev here to make one)"
mkdir -p /dev/v4l/by-id
ln -s ../../video0 /dev/v4l/by-id/platform-vivid-video-index0
dfgap-camera-check stream --device /dev/v4l/by-id/platform-vivid-video-index0 --format YUYV --size 640x480 --frames 5 \
  | tee /tmp/by-id.log
grep -q "by-id/platform-vivid-video-index0 (/dev/video0): vivid" /tmp/by-id.log

echo "-- latest frame under a consumer taking 500 ms a frame"
dfgap-camera-check latest --device "$dev" --format YUYV --size 640x480 --fps 30 --frames 8 --consumer-ms 500

echo "-- capture into a recording, then replay it"
dfgap-camera capture --source "v4l2:$dev" --format NV12 --size 640x480 --frames 12 --out /tmp/rec --min-free-bytes 0 \
  --segment-bytes 2000000
dfgap-camera inspect /tmp/rec --quiet | tee /tmp/inspect.log
grep -q "^frames 12, problems 0" /tmp/inspect.log

echo "-- unplug while streaming"
dfgap-camera-check unplug --device "$dev" --format YUYV --size 640x480 --fps 30 --frames 20 --seconds 120 \
  > /tmp/unplug.log 2>&1 &
pid=$!
limit=$(( $(ms) + 60000 ))
until grep -q "HIL-CAM streaming" /tmp/unplug.log; do
  [ "$(ms)" -lt "$limit" ] || { cat /tmp/unplug.log; echo "never streamed"; exit 1; }
  sleep 0.1
done
if rmmod vivid 2> /tmp/rmmod.err; then
  echo "rmmod vivid while streaming: removed"
else
  # An open node holds the module (the character device's owner); unbinding the driver is the
  # unplug itself (what a USB disconnect does), after which the module goes.
  echo "rmmod vivid while streaming: refused ($(cat /tmp/rmmod.err)); unbinding vivid.0 instead"
  echo vivid.0 > /sys/bus/platform/drivers/vivid/unbind
  limit=$(( $(ms) + 30000 ))
  until grep -q " lost (" /tmp/unplug.log; do
    [ "$(ms)" -lt "$limit" ] || { cat /tmp/unplug.log; echo "loss not reported"; exit 1; }
    sleep 0.1
  done
  limit=$(( $(ms) + 30000 ))
  until rmmod vivid 2>/dev/null; do
    [ "$(ms)" -lt "$limit" ] || { echo "rmmod vivid still refused after the loss"; exit 1; }
    sleep 0.2
  done
  echo "rmmod vivid after the loss: removed"
fi
[ ! -e "$dev" ] || { echo "$dev still there"; exit 1; }
sleep 1
modprobe vivid $vivid_params
echo "vivid loaded again"
rc=0
wait "$pid" || rc=$?
cat /tmp/unplug.log
[ "$rc" -eq 0 ]
echo "camera_v4l2: all checks passed"
