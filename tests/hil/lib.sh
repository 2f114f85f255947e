# shellcheck shell=bash
# The emulated machines' shared preparation, sourced by tests/hil/hil.sh (busybox guests) and
# tests/boot/boot_test.sh (a Debian guest with systemd): the verdict helpers, this machine's
# kernel, its sources, the uncompressed kernel and the out-of-tree modules, cached by content
# hash under $DFGAP_HIL_CACHE (default ~/.cache/dfgap/hil), and the guest module trees. The
# caller sets $test (its name in messages) before sourcing. Facts: ../shared/design/hil.md.

hil_lib=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/lib.sh
hil_dir=$(dirname "$hil_lib")
cache=${DFGAP_HIL_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/dfgap/hil}

skip() { echo "hil: SKIP $test: $*"; exit 77; }
fail() { echo "hil: FAIL $test: $*"; exit 1; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }
hash_of() { sha256sum "$@" | cut -d' ' -f1 | sha256sum | cut -c1-16; }  # contents only, not paths

# What only the machine decides (not a missing package, which is a setup failure), then this
# machine's kernel: $kver, $headers, $source_tar, $source_dir, $moddir.
hil_find_kernel() {
  [ "$(uname -m)" = x86_64 ] || skip "the harness boots an x86-64 kernel; this machine is $(uname -m)"
  local tool
  for tool in qemu-system-x86_64 busybox cpio make gcc xz ldd sha256sum flock awk depmod modinfo "$@"; do
    command -v "$tool" >/dev/null || fail "missing $tool: run deploy/setup.sh"
  done
  kver=$(ls /boot/vmlinuz-* 2>/dev/null | sed 's|.*/vmlinuz-||' | sort -V | tail -1)
  [ -n "$kver" ] || fail "no /boot/vmlinuz-*: install linux-image-amd64 (deploy/setup.sh)"
  headers=/usr/src/linux-headers-$kver
  [ -d "$headers" ] || fail "no $headers: install linux-headers-amd64 matching $kver (deploy/setup.sh)"
  source_tar=$(ls /usr/src/linux-source-*.tar.xz 2>/dev/null | sort -V | tail -1)
  [ -n "$source_tar" ] || fail "no /usr/src/linux-source-*.tar.xz: install linux-source (deploy/setup.sh)"
  source_dir=$(basename "$source_tar" .tar.xz)
  moddir=/lib/modules/$kver
}

# Under the cache lock (fd 9, held until the caller closes it): $sdir (the kernel source files
# needed), $kdir/vmlinux (the kernel, uncompressed) and $mdir/*.ko (gpio-sim, irq_sim, vimc).
hil_prepare_kernel() {
  mkdir -p "$cache"
  exec 9>"$cache/.lock"
  flock 9  # one preparation at a time; runs after it share the cache

  # The source tarball is 140 MB: its key is the md5 dpkg recorded when it installed it.
  local source_key t tmp vimc_dir f
  source_key=$(grep -h -m1 "  ${source_tar#/}\$" /var/lib/dpkg/info/*.md5sums 2>/dev/null | cut -d' ' -f1 | head -1)
  [ -n "$source_key" ] || source_key=$(sha256sum "$source_tar" | cut -d' ' -f1)

  # 1. The few source files needed, in one pass over the tarball (--occurrence stops reading
  #    once all are found): extract-vmlinux, gpio-sim and irq_sim, vimc.
  local vimc_files="vimc-capture.c vimc-common.c vimc-common.h vimc-core.c vimc-debayer.c vimc-lens.c vimc-scaler.c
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
    "$headers/Module.symvers" "$hil_dir/modules/Kbuild" "$hil_dir/modules/vimc.Kbuild" "$hil_lib")
  if [ ! -f "$mdir/vimc.ko" ]; then
    t=$(now)
    tmp=$(mktemp -d "$cache/tmp.XXXXXX")
    mkdir -p "$tmp/build/vimc"
    cp "$sdir/gpio-sim.c" "$sdir/gpiolib.h" "$sdir/irq_sim.c" "$hil_dir/modules/Kbuild" "$tmp/build/"
    cp "$sdir"/vimc/* "$tmp/build/vimc/" && cp "$hil_dir/modules/vimc.Kbuild" "$tmp/build/vimc/Kbuild"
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
}

hil_norm() { echo "$1" | tr _ -; }
# The host path (relative to $moddir) of a module by name, from modules.dep.
hil_module_path() {
  awk -F: -v want="$(hil_norm "$1")" '{ n = $1; sub(/.*\//, "", n); sub(/\.ko(\.xz|\.zst|\.gz)?$/, "", n);
    gsub(/_/, "-", n); if (n == want) { print $1; exit } }' "$moddir/modules.dep"
}

# The host module files (paths relative to $moddir) for the named modules, every module any of
# them or of ours ($mdir/*.ko) needs (modules.dep) included, ours left out: $hil_host_paths.
# A name that is built into this kernel (modules.builtin) is no module and needs nothing.
hil_host_modules() {
  local wanted="$*" ko m p
  for ko in "$mdir"/*.ko; do wanted="$wanted $(modinfo -F depends "$ko" | tr , ' ')"; done
  hil_host_paths=""
  for m in $wanted; do
    case " irq-sim gpio-sim vimc " in *" $(hil_norm "$m") "*) continue ;; esac  # ours
    p=$(hil_module_path "$m")
    if [ -z "$p" ]; then
      grep -q "/$(hil_norm "$m" | sed 's/-/[-_]/g')\.ko\$" "$moddir/modules.builtin" && continue
      fail "module $m not in $moddir/modules.dep"
    fi
    hil_host_paths="$hil_host_paths $p $(grep -m1 "^$p:" "$moddir/modules.dep" | cut -d: -f2)"
  done
  hil_host_paths=$(printf '%s\n' $hil_host_paths | sort -u)
}

# ROOT/lib/modules/<version>: the host modules of $hil_host_paths (decompressed) and ours under
# extra/, with the guest's own modules.dep from depmod, so guests load them with modprobe.
hil_module_tree() {
  local root=$1 p dest
  mkdir -p "$root$moddir/extra"
  cp "$mdir"/*.ko "$root$moddir/extra/"
  for p in $hil_host_paths; do
    dest=$root$moddir/${p%.xz}
    mkdir -p "$(dirname "$dest")"
    case "$p" in *.xz) xz -dc "$moddir/$p" > "$dest" ;; *) cp "$moddir/$p" "$dest" ;; esac
  done
  cp "$moddir/modules.builtin" "$moddir/modules.builtin.modinfo" "$root$moddir/" 2>/dev/null || true
  : > "$root$moddir/modules.order"
  depmod -b "$root" "$kver" || fail "depmod for the guest's modules failed"
}

# The host's module files hil_module_tree copies, for cache keys. (Ours are keyed by $mdir's
# name, the hash of their inputs: their bytes differ between builds, with the build folder in
# their debug information.)
hil_host_module_files() {
  local p
  for p in $hil_host_paths; do echo "$moddir/$p"; done
}
