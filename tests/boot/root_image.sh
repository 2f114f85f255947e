# shellcheck shell=bash
# The boot test's root image (sourced by tests/boot/boot_test.sh; this file is part of the image's
# cache key): Debian bookworm minbase from this machine's apt sources with systemd, udev, kmod
# and the package's Depends, the kernel's modules for the guest (tests/hil/lib.sh), and the
# test's own units from tests/boot/image/: a raw ext4 disk image made with mkfs.ext4 -d, cached
# under $boot_cache by the hash of its recipe. Sets $image.

# boot_root_image DEB, with $boot_cache locked by the caller.
boot_root_image() {
  local deb=$1 depends packages sources codename f recipe image_files image_key t tmp r size_mb
  # The package's runtime dependencies, installed in the image once so that a run only needs
  # `dpkg -i`: each of Depends' items by its first alternative, versions left to dpkg's check.
  depends=$(dpkg-deb -f "$deb" Depends)
  packages=$(echo "$depends" | tr ',' '\n' | sed -e 's/|.*//' -e 's/(.*)//' -e 's/:any//' -e 's/[[:space:]]//g' |
    sed '/^$/d' | sort -u | tr '\n' ',')
  # The Debian archive this machine uses (its apt sources, the archive and security entries).
  sources=$(mktemp)
  codename=$(. /etc/os-release && echo "$VERSION_CODENAME")
  {
    cat /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null | grep -E '^deb ' || true
    for f in /etc/apt/sources.list.d/*.sources; do
      [ -f "$f" ] || continue
      awk 'function flush(  i, j, n, m, us, ss) { if (t ~ /(^| )deb( |$)/) { n = split(u, us, " "); m = split(s, ss, " ")
          for (i = 1; i <= n; i++) for (j = 1; j <= m; j++) print "deb " us[i] " " ss[j] " " c } t = u = s = c = "" }
        /^[[:space:]]*$/ { flush(); next }
        /^Types:/ { sub(/^Types:[[:space:]]*/, ""); t = $0 } /^URIs:/ { sub(/^URIs:[[:space:]]*/, ""); u = $0 }
        /^Suites:/ { sub(/^Suites:[[:space:]]*/, ""); s = $0 } /^Components:/ { sub(/^Components:[[:space:]]*/, ""); c = $0 }
        END { flush() }' "$f"
    done
  } | awk -v cn="$codename" '$2 ~ /\/debian(-security)?\/?$/ && $3 ~ "^" cn' |
    sort -u > "$sources"
  [ -s "$sources" ] || fail "no Debian $codename archive in /etc/apt/sources.list*: the image is made from it"

  # The recipe: the package list with the archive it comes from, this file, the image's files
  # and the guest's modules.
  recipe=$(mktemp)
  { echo "$packages"; cat "$sources"; basename "$mdir"; } > "$recipe"
  mapfile -t image_files < <(find "$here/image" -type f | sort)  # one word each: the checkout's path may hold spaces
  image_key=$(hash_of "$recipe" "${BASH_SOURCE[0]}" "${image_files[@]}" $(hil_host_module_files))
  image=$boot_cache/root-$image_key.img
  if [ ! -f "$image" ]; then
    t=$(now)
    tmp=$(mktemp -d "$boot_cache/tmp.XXXXXX")
    echo "boot: building the root image (bookworm minbase, systemd, ${packages%,})"
    # Retries: a mirror can answer one fetch badly (a short read, a file replaced mid-update).
    # Descriptors above 2 closed for it: mmdebstrap gives apt a pipe on the lowest free descriptor
    # and names it in a `cat >&N` hook that apt runs with /bin/sh, and dash reads only one digit
    # there, so with 3-10 held by whoever runs us (the cache lock, ctest, a CI runner) the hook
    # fails with "Bad fd number". The subshell's copy of the lock goes; ours stays held.
    ( for fd in /proc/self/fd/*; do
        n=${fd##*/}
        if [ "$n" -gt 2 ]; then eval "exec $n>&-" 2>/dev/null || true; fi
      done
      exec mmdebstrap --verbose --variant=minbase --mode=root --aptopt='Acquire::Retries "4"' \
        --include="systemd-sysv,udev,kmod,${packages%,}" \
        "$codename" "$tmp/root" "$sources" ) > "$tmp/mmdebstrap.log" 2>&1 ||
      { tail -n 40 "$tmp/mmdebstrap.log"; rm -rf "$tmp" "$sources" "$recipe"; fail "mmdebstrap of the root image failed (the Debian archive reachable?)"; }
    r=$tmp/root
    hil_module_tree "$r"
    echo dfgap-boot > "$r/etc/hostname"
    echo '/dev/vda / ext4 rw,errors=remount-ro 0 1' > "$r/etc/fstab"
    : > "$r/etc/machine-id"
    install -D -m 644 "$here/image/modules-load.conf" "$r/etc/modules-load.d/dfgap-boot-test.conf"
    install -D -m 644 "$here/image/eth.network" "$r/etc/systemd/network/10-eth.network"
    install -D -m 755 "$here/image/report.sh" "$r/usr/local/lib/dfgap-boot-test/report.sh"
    install -D -m 755 "$here/image/gpio-sim-chip.sh" "$r/usr/local/lib/dfgap-boot-test/gpio-sim-chip.sh"
    install -m 644 "$here/image/dfgap-boot-report.service" "$here/image/dfgap-boot-gpio-sim.service" "$r/etc/systemd/system/"
    for f in "$here"/image/dfgap-edge.service.d/*.conf; do
      if [ -f "$f" ]; then install -D -m 644 "$f" "$r/etc/systemd/system/dfgap-edge.service.d/${f##*/}"; fi
    done
    chroot "$r" systemctl enable --quiet systemd-networkd.service dfgap-boot-report.service dfgap-boot-gpio-sim.service
    rm -rf "$r/var/cache/apt/archives"/*.deb "$r/var/lib/apt/lists"/*_Packages
    size_mb=$(( $(du -sm "$r" | cut -f1) * 3 / 2 + 512 ))
    truncate -s "${size_mb}M" "$tmp/root.img"
    mkfs.ext4 -q -F -L dfgap-root -d "$r" "$tmp/root.img" ||
      { rm -rf "$tmp" "$sources" "$recipe"; fail "mkfs.ext4 -d of the root image failed"; }
    mv "$tmp/root.img" "$image" && rm -rf "$tmp"
    echo "boot: root image ${size_mb} MB built in $(since "$t") s"
  fi
  rm -f "$sources" "$recipe"
}
