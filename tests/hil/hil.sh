#!/usr/bin/env bash
# The emulated-machine harness: boots this machine's Debian kernel under qemu (TCG) with a small
# busybox initramfs and runs one guest test from tests/hil/guest/ against real kernel drivers
# (Debian's vivid and configfs; gpio-sim, irq_sim and vimc built out of tree). Usage:
#
#   tests/hil/hil.sh TEST [--copy PATH]... [--data FILE]... [BINARY...]
#
# BINARY files (and the shared libraries ldd names for them) are copied into the guest's
# /hil/bin; a --copy PATH (a system file, or a shared object or program whose libraries come
# along) goes to the same path in the guest (libcamera's IPA modules and their data); a --data
# FILE (a model file) goes to the guest's /hil/data/<its name>, whatever the checkout's path (the
# guest mounts a tmpfs on /tmp). The guest's /hil/copied lists the guest's paths, one a line. Guest tests share helpers from guest/lib/
# (in the guest: /hil/tests/lib/). Every module lives in
# the guest's /lib/modules/<version> with a modules.dep, so guest tests load what they need with
# modprobe (and can rmmod and modprobe again). Exit status: 0 PASS, 1 FAIL, 77 when this machine
# cannot run it at all (printed). Slow inputs are built once and cached by content hash under
# $DFGAP_HIL_CACHE (default ~/.cache/dfgap/hil, outside the checkout so that clean clones on one
# machine share it): the kernel sources needed, the uncompressed kernel, the out-of-tree modules,
# the base initramfs (one, with every module); the shared steps are in lib.sh. Facts behind the
# choices: ../shared/design/hil.md.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
test=${1:?usage: hil.sh TEST [BINARY...]}
shift
source "$here/lib.sh"  # skip, fail, the kernel and the out-of-tree modules (shared with tests/boot)
[ -f "$here/guest/$test.sh" ] || fail "no guest test $here/guest/$test.sh"
t_start=$(now)

hil_find_kernel
hil_prepare_kernel  # steps 1-3, under the cache lock

# 4. The base initramfs: busybox, PID 1, and every module in /lib/modules/<version>: ours under
#    extra/, and from this machine's kernel the ones the tests name (vivid) and all that any of
#    them needs (modules.dep), decompressed; depmod writes the guest's modules.dep.
hil_host_modules configfs vivid
base=$cache/base-$(hash_of /bin/busybox "$mdir"/*.ko $(hil_host_module_files) "$here/init").cpio
if [ ! -f "$base" ]; then
  tmp=$(mktemp -d "$cache/tmp.XXXXXX")
  mkdir -p "$tmp/root/bin" "$tmp/root/dev" "$tmp/root/proc" "$tmp/root/sys"
  cp /bin/busybox "$tmp/root/bin/busybox"
  cp "$here/init" "$tmp/root/init"
  hil_module_tree "$tmp/root"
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
mkdir -p "$run/root/hil/bin" "$run/root/hil/tests" "$run/root/hil/data"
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
    case "$src" in /tmp/* | /run/* | /proc/* | /sys/* | /dev/* | *' '*)
      fail "--copy: $src would be hidden in the guest or has a space; use --data" ;;
    esac
    mkdir -p "$run/root$(dirname "$src")"
    cp -L "$src" "$run/root$src"
    echo "$src" >> "$run/root/hil/copied"
    with_libraries "$src"
    continue
  fi
  if [ "$1" = --data ]; then
    src=${2:?--data needs a file}
    shift 2
    [ -f "$src" ] || fail "--data: no file $src"
    name=$(basename "$src")
    [ ! -e "$run/root/hil/data/$name" ] || fail "--data: two files named $name"
    cp -L "$src" "$run/root/hil/data/$name"
    echo "/hil/data/$name" >> "$run/root/hil/copied"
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
