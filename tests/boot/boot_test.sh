#!/usr/bin/env bash
# The boot test: an emulated machine boots Debian bookworm with systemd from a disk image, the
# freshly built .deb is installed with dpkg at that boot, and the host checks the service as a
# board's integrator would see it (tests/boot/drive.py): the unit reaches active (READY=1 after
# the model and the vivid camera are up), a Modbus TCP client on the host reads the heartbeat
# and the frame counter through a port forward, and a SIGSTOP of the service ends in a watchdog
# kill and a restart. Usage:
#
#   tests/boot/boot_test.sh DEB
#
# Exit status as tests/hil/hil.sh: 0 PASS, 1 FAIL, 77 when this machine cannot run it at all.
# The kernel and the out-of-tree modules come from hil.sh's cache (tests/hil/lib.sh); the root
# image (tests/boot/root_image.sh: bookworm minbase, systemd and the .deb's Depends, the kernel's
# modules, the test's units from tests/boot/image/) and its initrd are built once and cached by
# content hash under $DFGAP_BOOT_CACHE (default ~/.cache/dfgap/boot). Each run boots a
# copy-on-write qcow2 overlay of the image, so the cached image stays as built.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
test=boot_service
source "$root/tests/hil/lib.sh"  # skip, fail, hash_of, the kernel and the modules
source "$here/root_image.sh"
deb=${1:?usage: boot_test.sh DEB}
[ -f "$deb" ] || fail "no package $deb (build it: ninja -C build deb)"
deb=$(readlink -f "$deb")
t_start=$(now)

hil_find_kernel qemu-img mmdebstrap mkfs.ext4 dpkg-deb /usr/bin/python3
[ "$(id -u)" -eq 0 ] || skip "building the root image (mmdebstrap, mkfs.ext4 -d with owners) needs root"
hil_prepare_kernel  # the cache lock stays held until the module files are copied (step 2)
hil_host_modules configfs vivid virtio_pci virtio_blk virtio_net crc32c_generic ext4

boot_cache=${DFGAP_BOOT_CACHE:-$(dirname "$cache")/boot}
mkdir -p "$boot_cache"
exec 8>"$boot_cache/.lock"
flock 8  # one image build at a time; boots share the result

# 1. The root image (tests/boot/root_image.sh): $image.
boot_root_image "$deb"

# 2. The initrd: busybox, its PID 1 and the modules to mount the root disk.
recipe=$(mktemp)
trap 'rm -f "$recipe"' EXIT
basename "$mdir" > "$recipe"
initrd=$boot_cache/initrd-$(hash_of "$recipe" /bin/busybox "$here/initrd-init" $(hil_host_module_files)).cpio
if [ ! -f "$initrd" ]; then
  tmp=$(mktemp -d "$boot_cache/tmp.XXXXXX")
  mkdir -p "$tmp/root/bin" "$tmp/root/dev" "$tmp/root/proc" "$tmp/root/sys"
  cp /bin/busybox "$tmp/root/bin/busybox"
  cp "$here/initrd-init" "$tmp/root/init"
  hil_module_tree "$tmp/root"
  (cd "$tmp/root" && find . | cpio -o -H newc --quiet) > "$tmp/initrd.cpio"
  mv "$tmp/initrd.cpio" "$initrd" && rm -rf "$tmp"
fi
for old in "$boot_cache"/root-*.img "$boot_cache"/initrd-*.cpio "$boot_cache"/tmp.*; do
  case "$old" in "$image" | "$initrd") ;; *) rm -rf "$old" ;; esac  # another recipe's
done
exec 8>&- 9>&-

# 3. This run: the package packed into the initrd (installed there with the image's dpkg) and a
#    copy-on-write overlay of the image.
run=$(mktemp -d)
trap 'rm -rf "$run" "$recipe"' EXIT
mkdir -p "$run/pkg/pkg"
cp "$deb" "$run/pkg/pkg/"
(cd "$run/pkg" && find . | cpio -o -H newc --quiet) > "$run/pkg.cpio"
cat "$initrd" "$run/pkg.cpio" > "$run/initrd.cpio"
qemu-img create -q -f qcow2 -b "$image" -F raw "$run/overlay.qcow2"
echo "boot: prepared in $(since "$t_start") s"

# 4. Boot and check (drive.py prints the verdict and the timings).
PYTHONDONTWRITEBYTECODE=1 /usr/bin/python3 "$here/drive.py" --kernel "$kdir/vmlinux" --initrd "$run/initrd.cpio" \
  --disk "$run/overlay.qcow2" --dir "$run" && rc=0 || rc=$?
echo "boot: $test: total $(since "$t_start") s"
[ "$rc" -eq 0 ] && { echo "boot: PASS $test"; exit 0; }
fail "see above (drive.py exit $rc)"
