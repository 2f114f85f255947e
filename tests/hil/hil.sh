#!/usr/bin/env bash
# The emulated-machine harness: boots this machine's Debian kernel under qemu (TCG) with a small
# busybox initramfs and runs one guest test from tests/hil/guest/ against real kernel drivers
# (Debian's vivid and configfs; gpio-sim, irq_sim and vimc built out of tree). Usage:
#
#   tests/hil/hil.sh TEST [--copy PATH]... [BINARY...]
#
# BINARY files (and the shared libraries ldd names for them) are copied into the guest's
# /hil/bin; a --copy PATH (a file, or a shared object or program whose libraries come along) goes
# to the same path in the guest (libcamera's IPA modules and their data, a model file), and the
# guest's /hil/copied lists those paths, one a line. Guest tests share helpers from guest/lib/
# (in the guest: /hil/tests/lib/). Every module lives in
# the guest's /lib/modules/<version> with a modules.dep, so guest tests load what they need with
# modprobe (and can rmmod and modprobe again). Exit status: 0 PASS, 1 FAIL, 77 when this machine
# cannot run it at all (printed). Slow inputs are built once and cached by content hash under
# $DFGAP_HIL_CACHE (default ~/.cache/dfgap/hil, outside the checkout so that clean clones on one
# machine share it): the kernel sources needed, the uncompressed kernel, the out-of-tree modules,
# the base initramfs (one, with every module). Facts behind the choices: ../shared/design/hil.md.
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
for tool in qemu-system-x86_64 busybox cpio make gcc xz ldd sha256sum flock awk depmod modinfo; do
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
#    all are found): extract-vmlinux, gpio-sim and irq_sim, vimc.
vimc_files="vimc-capture.c vimc-common.c vimc-common.h vimc-core.c vimc-debayer.c vimc-lens.c vimc-scaler.c
  vimc-sensor.c vimc-streamer.c vimc-streamer.h"
sdir=$cache/src-$(echo "$source_key" | cut -c1-16)
if [ ! -f "$sdir/irq_sim.c" ] || [ ! -f "$sdir/vimc/vimc-streamer.h" ]; then
  t=$(now)
  tmp=$(mktemp -d "$cache/tmp.XXXXXX")
  vimc_dir=$source_dir/drivers/media/test-drivers/vimc
  tar -xJf "$source_tar" -C "$tmp" --occurrence "$source_dir/scripts/extract-vmlinux" \
    "$source_dir/drivers/gpio/gpio-sim.c" "$source_dir/drivers/gpio/gpiolib.h" "$source_dir/kernel/irq/irq_sim.c" \
    $(for f in $vimc_files; do echo "$vimc_dir/$f"; done) || fail "$source_tar lacks a file the harness needs"
  mkdir -p "$tmp/src/vimc"
  mv "$tmp/$source_dir/scripts/extract-vmlinux" "$tmp/$source_dir/drivers/gpio/gpio-sim.c" \
     "$tmp/$source_dir/drivers/gpio/gpiolib.h" "$tmp/$source_dir/kernel/irq/irq_sim.c" "$tmp/src/"
  for f in $vimc_files; do mv "$tmp/$vimc_dir/$f" "$tmp/src/vimc/"; done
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
mdir=$cache/modules-$(hash_of "$sdir/gpio-sim.c" "$sdir/irq_sim.c" "$sdir/gpiolib.h" "$sdir"/vimc/* \
  "$headers/Module.symvers" "$here/modules/Kbuild" "$here/modules/vimc.Kbuild" "$0")
if [ ! -f "$mdir/vimc.ko" ]; then
  t=$(now)
  tmp=$(mktemp -d "$cache/tmp.XXXXXX")
  mkdir -p "$tmp/build/vimc"
  cp "$sdir/gpio-sim.c" "$sdir/gpiolib.h" "$sdir/irq_sim.c" "$here/modules/Kbuild" "$tmp/build/"
  cp "$sdir"/vimc/* "$tmp/build/vimc/" && cp "$here/modules/vimc.Kbuild" "$tmp/build/vimc/Kbuild"
  # irq_sim is built in or absent in distribution kernels: as a module it may not use
  # irq_to_desc(); generic_handle_irq() does the same for it. And it needs a licence line.
  sed -i 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq(irqnum);/' "$tmp/build/irq_sim.c"
  grep -q 'generic_handle_irq(irqnum)' "$tmp/build/irq_sim.c" || fail "irq_sim.c: the irq_to_desc patch no longer applies"
  printf '#include <linux/module.h>\nMODULE_LICENSE("GPL");\n' >> "$tmp/build/irq_sim.c"
  make -s -j"$(nproc)" -C "$headers" M="$tmp/build" modules > "$tmp/build.log" 2>&1 ||
    { cat "$tmp/build.log"; fail "building gpio-sim, irq_sim and vimc out of tree failed"; }
  mkdir -p "$mdir" && cp "$tmp/build/irq_sim.ko" "$tmp/build/gpio-sim.ko" "$tmp/build/vimc/vimc.ko" "$mdir/" && rm -rf "$tmp"
  echo "hil: gpio-sim, irq_sim and vimc built in $(since "$t") s"
fi

# 4. The base initramfs: busybox, PID 1, and every module in /lib/modules/<version>: ours under
#    extra/, and from this machine's kernel the ones the tests name (vivid) and all that any of
#    them needs (modules.dep), decompressed; depmod writes the guest's modules.dep.
host_modules="configfs vivid"
moddir=/lib/modules/$kver
norm() { echo "$1" | tr _ -; }
# The host path (relative to $moddir) of a module by name, from modules.dep.
module_path() {
  awk -F: -v want="$(norm "$1")" '{ n = $1; sub(/.*\//, "", n); sub(/\.ko(\.xz|\.zst|\.gz)?$/, "", n);
    gsub(/_/, "-", n); if (n == want) { print $1; exit } }' "$moddir/modules.dep"
}
wanted=$host_modules
for ko in "$mdir"/*.ko; do wanted="$wanted $(modinfo -F depends "$ko" | tr , ' ')"; done
host_paths=""
for m in $wanted; do
  case " irq-sim gpio-sim vimc " in *" $(norm "$m") "*) continue ;; esac  # ours
  p=$(module_path "$m")
  [ -n "$p" ] || { [ "$m" = configfs ] && continue; fail "module $m not in $moddir/modules.dep"; }  # configfs may be built in
  host_paths="$host_paths $p $(grep -m1 "^$p:" "$moddir/modules.dep" | cut -d: -f2)"
done
host_paths=$(printf '%s\n' $host_paths | sort -u)
base=$cache/base-$(hash_of /bin/busybox "$mdir"/*.ko $(for p in $host_paths; do echo "$moddir/$p"; done) "$here/init").cpio
if [ ! -f "$base" ]; then
  tmp=$(mktemp -d "$cache/tmp.XXXXXX")
  mkdir -p "$tmp/root/bin" "$tmp/root/dev" "$tmp/root/proc" "$tmp/root/sys" "$tmp/root$moddir/extra"
  cp /bin/busybox "$tmp/root/bin/busybox"
  cp "$here/init" "$tmp/root/init"
  cp "$mdir"/*.ko "$tmp/root$moddir/extra/"
  for p in $host_paths; do
    dest=$tmp/root$moddir/${p%.xz}
    mkdir -p "$(dirname "$dest")"
    case "$p" in *.xz) xz -dc "$moddir/$p" > "$dest" ;; *) cp "$moddir/$p" "$dest" ;; esac
  done
  cp "$moddir/modules.builtin" "$moddir/modules.builtin.modinfo" "$tmp/root$moddir/" 2>/dev/null || true
  : > "$tmp/root$moddir/modules.order"
  depmod -b "$tmp/root" "$kver" || fail "depmod for the guest's modules failed"
  (cd "$tmp/root" && find . | cpio -o -H newc --quiet) > "$tmp/base.cpio"
  mv "$tmp/base.cpio" "$base" && rm -rf "$tmp"
fi
# Older entries (another kernel, an edited recipe) are dropped.
for old in "$cache"/src-* "$cache"/kernel-* "$cache"/modules-* "$cache"/base-*.cpio "$cache"/tmp.*; do
  case "$old" in "$sdir" | "$kdir" | "$mdir" | "$base") ;; *) rm -rf "$old" ;; esac  # libs-*: below
done
exec 9>&-

# 5. This run's files: the binaries and the guest tests (small, packed every time), and the
#    shared libraries they and the --copy files need, packed once per set of libraries (cached by
#    paths and contents; OpenCV alone brings some 200 MB) and kept for a week since last use.
run=$(mktemp -d)
trap 'rm -rf "$run"' EXIT
mkdir -p "$run/root/hil/bin" "$run/root/hil/tests"
cp "$here"/guest/*.sh "$run/root/hil/tests/"
cp -r "$here/guest/lib" "$run/root/hil/tests/lib"
: > "$run/root/hil/copied"
libs=""
with_libraries() {  # FILE: its shared libraries go into the guest at their paths
  ldd "$1" >/dev/null 2>&1 || return 0  # not dynamic
  libs="$libs $(ldd "$1" | grep -o '/[^ ]*' | tr '\n' ' ')"
}
while [ $# -gt 0 ]; do
  if [ "$1" = --copy ]; then
    src=${2:?--copy needs a path}
    shift 2
    [ -e "$src" ] || fail "--copy: no $src"
    mkdir -p "$run/root$(dirname "$src")"
    cp -L "$src" "$run/root$src"
    echo "$src" >> "$run/root/hil/copied"
    with_libraries "$src"
    continue
  fi
  bin=$(command -v "$1" || echo "$1")  # a bare name is looked up on PATH
  shift
  [ -x "$bin" ] || fail "not an executable: $bin"
  cp "$bin" "$run/root/hil/bin/"
  with_libraries "$bin"
done
libs=$(printf '%s\n' $libs | sort -u)
libcpio=$cache/libs-$({ printf '%s\n' $libs; [ -z "$libs" ] || sha256sum -- $(readlink -f $libs); } | sha256sum | cut -c1-16).cpio
if [ ! -f "$libcpio" ]; then
  exec 9>"$cache/.lock"
  flock 9
  tmp=$(mktemp -d "$cache/tmp.XXXXXX")
  mkdir -p "$tmp/root"
  for lib in $libs; do
    mkdir -p "$tmp/root$(dirname "$lib")"
    cp -L "$lib" "$tmp/root$lib"
  done
  (cd "$tmp/root" && find . | cpio -o -H newc --quiet) > "$tmp/libs.cpio"
  mv "$tmp/libs.cpio" "$libcpio" && rm -rf "$tmp"
  exec 9>&-
fi
touch "$libcpio"
find "$cache" -maxdepth 1 -name 'libs-*.cpio' -mtime +7 -delete
(cd "$run/root" && find . | cpio -o -H newc --quiet) > "$run/app.cpio"
cat "$base" "$libcpio" "$run/app.cpio" > "$run/initrd.cpio"  # the kernel unpacks concatenated archives in turn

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
