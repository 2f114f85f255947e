#!/usr/bin/env bash
# The emulated-machine harness: boots this machine's Debian kernel under qemu (TCG) with a small
# busybox initramfs and runs one guest test from tests/hil/guest/ against real kernel drivers
# (gpio-sim, built out of tree). Usage:
#
#   tests/hil/hil.sh TEST [BINARY...]
#
# BINARY files (and the shared libraries ldd names for them) are copied into the guest's
# /hil/bin. Exit status: 0 PASS, 1 FAIL, 77 when this machine cannot run it at all (printed).
# Slow inputs are built once and cached by content hash under $DFGAP_HIL_CACHE (default
# ~/.cache/dfgap/hil, outside the checkout so that clean clones on one machine share it): the
# uncompressed kernel, the modules, the base initramfs. Facts behind the choices: ../shared/design/hil.md.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
cache=${DFGAP_HIL_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/dfgap/hil}
test=${1:?usage: hil.sh TEST [BINARY...]}
shift
[ -f "$here/guest/$test.sh" ] || { echo "hil: no guest test $here/guest/$test.sh"; exit 1; }

skip() { echo "hil: SKIP $test: $*"; exit 77; }
fail() { echo "hil: FAIL $test: $*"; exit 1; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }
t_start=$(now)

# What only the machine decides (not a missing package, which is a setup failure).
[ "$(uname -m)" = x86_64 ] || skip "the harness boots an x86-64 kernel; this machine is $(uname -m)"
for tool in qemu-system-x86_64 busybox cpio make gcc xz ldd sha256sum flock awk; do
  command -v "$tool" >/dev/null || fail "missing $tool: run deploy/setup.sh"
done
kver=$(ls /boot/vmlinuz-* 2>/dev/null | sed 's|.*/vmlinuz-||' | sort -V | tail -1)
[ -n "$kver" ] || fail "no /boot/vmlinuz-*: install linux-image-amd64 (deploy/setup.sh)"
headers=/usr/src/linux-headers-$kver
[ -d "$headers" ] || fail "no $headers: install linux-headers-amd64 matching $kver (deploy/setup.sh)"
source_tar=$(ls /usr/src/linux-source-*.tar.xz 2>/dev/null | sort -V | tail -1)
[ -n "$source_tar" ] || fail "no /usr/src/linux-source-*.tar.xz: install linux-source (deploy/setup.sh)"
source_dir=$(basename "$source_tar" .tar.xz)

mkdir -p "$cache"
exec 9>"$cache/.lock"
flock 9  # one preparation at a time; runs after it share the cache

hash_of() { sha256sum "$@" | cut -d' ' -f1 | sha256sum | cut -c1-16; }  # contents only, not paths
# The source tarball is 140 MB: its key is the md5 dpkg recorded when it installed it.
source_key=$(grep -h -m1 "  ${source_tar#/}\$" /var/lib/dpkg/info/*.md5sums 2>/dev/null | cut -d' ' -f1 | head -1)
[ -n "$source_key" ] || source_key=$(sha256sum "$source_tar" | cut -d' ' -f1)

# 1. The few source files needed, in one pass over the tarball (--occurrence stops reading once
#    all are found): extract-vmlinux, gpio-sim and irq_sim.
sdir=$cache/src-$(echo "$source_key" | cut -c1-16)
if [ ! -f "$sdir/irq_sim.c" ]; then
  t=$(now)
  tmp=$(mktemp -d "$cache/tmp.XXXXXX")
  tar -xJf "$source_tar" -C "$tmp" --occurrence "$source_dir/scripts/extract-vmlinux" \
    "$source_dir/drivers/gpio/gpio-sim.c" "$source_dir/drivers/gpio/gpiolib.h" "$source_dir/kernel/irq/irq_sim.c"
  mkdir -p "$tmp/src"
  mv "$tmp/$source_dir/scripts/extract-vmlinux" "$tmp/$source_dir/drivers/gpio/gpio-sim.c" \
     "$tmp/$source_dir/drivers/gpio/gpiolib.h" "$tmp/$source_dir/kernel/irq/irq_sim.c" "$tmp/src/"
  rm -rf "$sdir" && mv "$tmp/src" "$sdir" && rm -rf "$tmp"
  echo "hil: sources taken from $source_tar in $(since "$t") s"
fi

# 2. The kernel, uncompressed once (the compressed one spends ~7 s unpacking itself under TCG).
kdir=$cache/kernel-$(hash_of "/boot/vmlinuz-$kver")
if [ ! -f "$kdir/vmlinux" ]; then
  t=$(now)
  tmp=$(mktemp -d "$cache/tmp.XXXXXX")
  sh "$sdir/extract-vmlinux" "/boot/vmlinuz-$kver" > "$tmp/vmlinux"
  [ -s "$tmp/vmlinux" ] || fail "extract-vmlinux gave nothing for /boot/vmlinuz-$kver"
  mkdir -p "$kdir" && mv "$tmp/vmlinux" "$kdir/vmlinux" && rm -rf "$tmp"
  echo "hil: kernel $kver uncompressed in $(since "$t") s"
fi

# 3. The out-of-tree modules, against the installed headers.
mdir=$cache/modules-$(hash_of "$sdir/gpio-sim.c" "$sdir/irq_sim.c" "$sdir/gpiolib.h" "$headers/Module.symvers" \
  "$here/modules/Kbuild" "$0")
if [ ! -f "$mdir/gpio-sim.ko" ]; then
  t=$(now)
  tmp=$(mktemp -d "$cache/tmp.XXXXXX")
  mkdir "$tmp/build"
  cp "$sdir/gpio-sim.c" "$sdir/gpiolib.h" "$sdir/irq_sim.c" "$here/modules/Kbuild" "$tmp/build/"
  # irq_sim is built in or absent in distribution kernels: as a module it may not use
  # irq_to_desc(); generic_handle_irq() does the same for it. And it needs a licence line.
  sed -i 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq(irqnum);/' "$tmp/build/irq_sim.c"
  grep -q 'generic_handle_irq(irqnum)' "$tmp/build/irq_sim.c" || fail "irq_sim.c: the irq_to_desc patch no longer applies"
  printf '#include <linux/module.h>\nMODULE_LICENSE("GPL");\n' >> "$tmp/build/irq_sim.c"
  make -s -j"$(nproc)" -C "$headers" M="$tmp/build" modules > "$tmp/build.log" 2>&1 ||
    { cat "$tmp/build.log"; fail "building gpio-sim out of tree failed"; }
  mkdir -p "$mdir" && cp "$tmp/build/irq_sim.ko" "$tmp/build/gpio-sim.ko" "$mdir/" && rm -rf "$tmp"
  echo "hil: gpio-sim and irq_sim built in $(since "$t") s"
fi

# 4. The base initramfs: busybox, the modules in load order, PID 1.
configfs=/lib/modules/$kver/kernel/fs/configfs/configfs.ko
[ -f "$configfs" ] || configfs=""  # built in on some kernels
base=$cache/base-$(hash_of /bin/busybox "$mdir/gpio-sim.ko" "$mdir/irq_sim.ko" ${configfs:+"$configfs"} "$here/init").cpio
if [ ! -f "$base" ]; then
  tmp=$(mktemp -d "$cache/tmp.XXXXXX")
  mkdir -p "$tmp/root/bin" "$tmp/root/hil/modules" "$tmp/root/dev" "$tmp/root/proc" "$tmp/root/sys"
  cp /bin/busybox "$tmp/root/bin/busybox"
  cp "$here/init" "$tmp/root/init"
  order=""
  if [ -n "$configfs" ]; then cp "$configfs" "$tmp/root/hil/modules/"; order="configfs"; fi
  cp "$mdir/irq_sim.ko" "$mdir/gpio-sim.ko" "$tmp/root/hil/modules/"
  printf '%s\n' $order irq_sim gpio-sim > "$tmp/root/hil/modules.order"
  (cd "$tmp/root" && find . | cpio -o -H newc --quiet) > "$tmp/base.cpio"
  mv "$tmp/base.cpio" "$base" && rm -rf "$tmp"
fi
# Older entries (another kernel, an edited recipe) are dropped.
for old in "$cache"/src-* "$cache"/kernel-* "$cache"/modules-* "$cache"/base-*.cpio "$cache"/tmp.*; do
  case "$old" in "$sdir" | "$kdir" | "$mdir" | "$base") ;; *) rm -rf "$old" ;; esac
done
exec 9>&-

# 5. This run's files (small, rebuilt every time): the binaries, their libraries, the guest tests.
run=$(mktemp -d)
trap 'rm -rf "$run"' EXIT
mkdir -p "$run/root/hil/bin" "$run/root/hil/tests"
cp "$here"/guest/*.sh "$run/root/hil/tests/"
for bin in "$@"; do
  bin=$(command -v "$bin" || echo "$bin")  # a bare name is looked up on PATH
  [ -x "$bin" ] || fail "not an executable: $bin"
  cp "$bin" "$run/root/hil/bin/"
  for lib in $(ldd "$bin" | grep -o '/[^ ]*'); do
    mkdir -p "$run/root$(dirname "$lib")"
    cp -L "$lib" "$run/root$lib"
  done
done
(cd "$run/root" && find . | cpio -o -H newc --quiet) > "$run/app.cpio"
cat "$base" "$run/app.cpio" > "$run/initrd.cpio"  # the kernel unpacks concatenated archives in turn

# 6. Boot under TCG (the nested /dev/kvm here does not run stock kernels) and read the verdict.
t_boot=$(now)
set +e
timeout "${DFGAP_HIL_TIMEOUT:-600}" qemu-system-x86_64 -accel tcg -cpu max -m 1024 -smp 2 -machine q35 \
  -display none -serial stdio -monitor none -no-reboot -nic none \
  -kernel "$kdir/vmlinux" -initrd "$run/initrd.cpio" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1 dfgap.test=$test" < /dev/null > "$run/console.log" 2>&1
qemu_rc=$?
set -e
cat "$run/console.log"
echo "hil: $test: boot and test $(since "$t_boot") s, total $(since "$t_start") s"
grep -q "^HIL: PASS $test" "$run/console.log" && exit 0
[ "$qemu_rc" -eq 124 ] && fail "qemu ran past ${DFGAP_HIL_TIMEOUT:-600} s"
fail "no PASS line on the console (qemu exit $qemu_rc)"
