# vimc out of tree (hil.sh copies this as vimc/Kbuild next to the driver's sources): the kernel's
# own Makefile builds it only under CONFIG_VIDEO_VIMC, which Debian leaves unset.
obj-m := vimc.o
vimc-y := vimc-core.o vimc-common.o vimc-streamer.o vimc-capture.o vimc-debayer.o vimc-scaler.o \
	vimc-sensor.o vimc-lens.o
