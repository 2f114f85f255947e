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
export LIBCAMERA_LOG_LEVELS="*:WARN"
dfgap-camera-check libcamera --format RGB24 --size 640x480 --frames 10 --buffers 4
echo "camera_libcamera: all checks passed"
