#!/usr/bin/env bash
# The arm64 sysroot of the cross build: Debian 12's arm64 packages of deploy/arm64-packages.txt
# (and their dependencies) unpacked by mmdebstrap from this machine's apt sources, without
# running any arm64 code. Prints the sysroot's path on its last line. Usage:
#
#   deploy/arm64-sysroot.sh
#
# Built once and cached by content hash (this script and the package list) under
# $DFGAP_SYSROOT_CACHE (default ~/.cache/dfgap), outside the checkout, so clean clones reuse it.
#
# Why not a multiarch install (dpkg --add-architecture arm64) on the build machine: Debian's
# libxnnpack-dev and libopencv-dev are not Multi-Arch: same, so the arm64 ones would replace the
# amd64 ones the native build links.
#
# What the sysroot has besides the files: a dpkg database (status, and each package's file list,
# shlibs and symbols files) written from the same .deb files, so dpkg-shlibdeps can compute the
# arm64 .deb's Depends from the sysroot (deploy/cross-dpkg-query). Absolute symlinks are made
# relative, so the sysroot can be moved and used with --sysroot / qemu-aarch64 -L.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cache=${DFGAP_SYSROOT_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/dfgap}
suite=bookworm

fail() { echo "arm64-sysroot: $*" >&2; exit 1; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.0f", b - a }'; }
for tool in mmdebstrap dpkg-deb sha256sum flock; do
  command -v "$tool" >/dev/null || fail "missing $tool: run deploy/setup.sh"
done

mapfile -t packages < <(sed -e 's/#.*//' -e '/^[[:space:]]*$/d' -e 's/[[:space:]]*$//' "$here/arm64-packages.txt")
((${#packages[@]})) || fail "no packages in $here/arm64-packages.txt"
key=$(cat "$0" "$here/arm64-packages.txt" | sha256sum | cut -c1-16)
sysroot=$cache/arm64-sysroot-$key

mkdir -p "$cache"
exec 9>"$cache/.arm64-sysroot.lock"
flock 9  # one build at a time; the others then find it done
if [ -f "$sysroot/.complete" ]; then
  echo "$sysroot"
  exit 0
fi

# This machine's Debian sources (deb822 or one-line files that name a Debian archive), so the
# sysroot comes from the same mirror and snapshot as the native packages.
sources=()
for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
  [ -f "$f" ] && grep -qE '^[^#]*(URIs:|deb ).*/debian' "$f" && sources+=("$f")
done
((${#sources[@]})) || fail "no Debian apt source in /etc/apt/sources.list*"

t=$(now)
echo "arm64-sysroot: building $sysroot (${#packages[@]} packages and their dependencies)" >&2
tmp=$(mktemp -d "$cache/arm64-sysroot-tmp.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
# extract: the packages' files only (no maintainer scripts, so no arm64 code runs here). The
# .deb files are kept in the target's apt cache for the dpkg database below.
mmdebstrap --quiet --variant=extract --arch=arm64 --mode=root --skip=cleanup/apt/cache \
  --include="$(IFS=,; echo "${packages[*]}")" "$suite" "$tmp/root" "${sources[@]}" >&2

# The dpkg database, as dpkg --unpack would record it.
admin=$tmp/root/var/lib/dpkg
mkdir -p "$admin/info" "$admin/updates"
: > "$admin/status"
printf 'arm64\n' > "$admin/arch"
printf '1\n' > "$admin/info/format"  # the multiarch layout: pkg:arm64.list for Multi-Arch: same
n=0
for deb in "$tmp/root"/var/cache/apt/archives/*.deb; do
  pkg=$(dpkg-deb -f "$deb" Package)
  name=$pkg
  [ "$(dpkg-deb -f "$deb" Multi-Arch)" = same ] && name=$pkg:arm64
  { dpkg-deb -f "$deb" | sed '/^Package:/a Status: install ok installed'; echo; } >> "$admin/status"
  dpkg-deb --fsys-tarfile "$deb" | tar -t | sed -e 's|^\./|/|' -e 's|/$||' -e 's|^$|/.|' > "$admin/info/$name.list"
  ctrl=$tmp/ctrl
  rm -rf "$ctrl" && mkdir "$ctrl" && dpkg-deb -e "$deb" "$ctrl"
  for f in shlibs symbols md5sums triggers; do
    [ -f "$ctrl/$f" ] && cp "$ctrl/$f" "$admin/info/$name.$f"
  done
  # The links that postinst scripts make with update-alternatives (libblas.so.3 and
  # liblapack.so.3, which OpenCV's libraries need at link time): "priority link path" lines.
  if [ -f "$ctrl/postinst" ]; then
    sed -e ':a' -e '/\\$/{N;s/\\\n//;ba}' "$ctrl/postinst" |
      awk '$1 == "update-alternatives" && $2 == "--install" {print $6, $3, $5}' >> "$tmp/alternatives"
  fi
  n=$((n + 1))
done
((n)) || fail "mmdebstrap left no .deb files in the target's apt cache"
# The highest priority per link, as update-alternatives' automatic mode picks.
if [ -f "$tmp/alternatives" ]; then
  sort -k1,1nr "$tmp/alternatives" | awk '!seen[$2]++' | while read -r _ link path; do
    if [ -e "$tmp/root$path" ] && [ ! -e "$tmp/root$link" ]; then
      ln -s "$(realpath -s -m --relative-to="$(dirname "$link")" "$path")" "$tmp/root$link"
    fi
  done
fi
rm -rf "$tmp/root"/var/cache/apt/archives/*.deb "$tmp/ctrl"

# Absolute symlinks (libfoo.so -> /lib/aarch64-linux-gnu/libfoo.so.1) would point into the build
# machine: each becomes relative to its own directory, lexically (-s: this machine's own
# symlinks, such as its merged /lib, must not take part).
while IFS= read -r -d '' link; do
  target=$(readlink "$link")
  rel=$(realpath -s -m --relative-to="$(dirname "${link#"$tmp/root"}")" "$target")
  ln -sfn "$rel" "$link"
done < <(find "$tmp/root" -type l -lname '/*' -print0)

# mmdebstrap's /dev entries: qemu-aarch64 -L looks a path up in the sysroot first, and its
# /dev/stdin (-> /proc/self/fd/0, no /proc there) must not hide the real one.
rm -rf "$tmp/root/dev"
touch "$tmp/root/.complete"
rm -rf "$sysroot"
mv "$tmp/root" "$sysroot"
echo "arm64-sysroot: $n packages, $(du -sh "$sysroot" | cut -f1), built in $(since "$t") s" >&2
echo "$sysroot"
