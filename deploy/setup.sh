#!/usr/bin/env bash
# Installs the Debian packages of deploy/build-packages.txt, what the build and the main job need
# (--all: deploy/debian-packages.txt's too, what only the tests and the training need; apt-get
# update only when something is missing), then configures build/ and builds the TARGETs given
# (all without any; --packages-only: stops before the build). Safe to run again.
# Usage: deploy/setup.sh [--all] [--packages-only] [TARGET...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

lists=(deploy/build-packages.txt)
packages_only=0
targets=()
for arg; do
  case $arg in
    --all) lists+=(deploy/debian-packages.txt) ;;
    --packages-only) packages_only=1 ;;
    *) targets+=("$arg") ;;
  esac
done
mapfile -t wanted < <(sed -e 's/#.*//' -e '/^[[:space:]]*$/d' -e 's/[[:space:]]*$//' "${lists[@]}")
# Installed packages and what they provide: a wanted package provided by an installed one counts
# (NodeSource's nodejs provides npm and conflicts with Debian's).
present=$(dpkg-query -W -f='${db:Status-Abbrev}|${Package}|${Provides}\n' 2>/dev/null |
  awk -F'|' '$1 ~ /^ii/ {print $2; n = split($3, p, ", "); for (i = 1; i <= n; i++) {sub(/ .*/, "", p[i]); print p[i]}}')
missing=()
for p in "${wanted[@]}"; do
  grep -qxF "$p" <<<"$present" || missing+=("$p")
done
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -qq
  # apt's own summary of what it downloads and unpacks, without its per-package lines.
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}" |
    { grep --line-buffered -E '^(Need to get|After this operation)' || true; }
fi

# torch finds BLAS through the alternatives system; pin OpenBLAS (the reference BLAS is ~10x slower).
arch=$(gcc -print-multiarch 2>/dev/null || echo x86_64-linux-gnu)
for lib in libblas.so.3 liblapack.so.3; do
  want=/usr/lib/$arch/openblas-openmp/$lib
  if [ -e "$want" ] && [ "$(readlink -f /etc/alternatives/$lib-$arch)" != "$(readlink -f "$want")" ]; then
    ${sudo:-} update-alternatives --set "$lib-$arch" "$want" >/dev/null
  fi
done

[ "$packages_only" = 1 ] && exit 0

launcher=()
if command -v ccache >/dev/null; then
  # A clean clone rebuilds everything (CI does on every stop); with the paths relative to the
  # checkout in ccache's hashes, a clone anywhere on the machine hits the cache.
  export CCACHE_BASEDIR=$root
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
# Warnings are errors in every run, not only in CI: one configuration, so the main job and the
# test command after it rebuild nothing (Debian 12's GCC 12 builds the project without warnings).
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DDFGAP_WERROR=ON "${launcher[@]}" --log-level=NOTICE
((${#targets[@]} == 0)) || targets=(--target "${targets[@]}")
cmake --build build -j"$(nproc)" "${targets[@]}"
