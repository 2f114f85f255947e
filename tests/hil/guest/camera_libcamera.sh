# Guest test (tests/hil/hil.sh camera_libcamera): the libcamera source on vimc (built out of
# tree) with Debian's vimc IPA module. There is no udev here: libcamera's enumerator asks libudev
# whether each device is initialised, which it reads from /run/udev/data/c<major>:<minor>, so
# that file is written for every media and video4linux node.
set -eu
modprobe vimc
mkdir -p /run/udev/data
for d in /sys/bus/media/devices/* /sys/class/video4linux/*; do
  [ -f "$d/dev" ] && echo "I:1" > "/run/udev/data/c$(cat "$d/dev")"
done
ls /run/udev/data
cd /tmp
export LIBCAMERA_LOG_LEVELS="*:ERROR"
# libcamera 0.0.3's vimc pipeline takes the scaler for a fixed x3 one and so wants sizes in
# multiples of 6: it proposes 636x480 for 640x480, which the source refuses (it never hands out
# another size than asked). 648x480 is the nearest it takes as asked.
echo "-- 640x480 must be refused, naming what libcamera proposes (the CHECK FAILED line below is that refusal)"
dfgap-camera-check libcamera --format RGB24 --size 640x480 --frames 1 2>&1 | tee /tmp/adjusted.log || true
grep -q "asked for 640x480 BGR888, the camera proposes 636x480" /tmp/adjusted.log
echo "-- 648x480 RGB24: sizes, sequence, content; a slow consumer"
dfgap-camera-check libcamera --format RGB24 --size 648x480 --frames 10 --buffers 4
echo "camera_libcamera: all checks passed"
