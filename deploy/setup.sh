#!/usr/bin/env bash
# Installs the Debian packages of deploy/debian-packages.txt (apt-get update only when something
# is missing), then configures and builds into build/ (--packages-only: stops before the build).
# Safe to run again. Warnings are errors when CI is set.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

mapfile -t wanted < <(sed -e 's/#.*//' -e '/^[[:space:]]*$/d' -e 's/[[:space:]]*$//' deploy/debian-packages.txt)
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
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# torch finds BLAS through the alternatives system; pin OpenBLAS (the reference BLAS is ~10x slower).
arch=$(gcc -print-multiarch 2>/dev/null || echo x86_64-linux-gnu)
for lib in libblas.so.3 liblapack.so.3; do
  want=/usr/lib/$arch/openblas-openmp/$lib
  if [ -e "$want" ] && [ "$(readlink -f /etc/alternatives/$lib-$arch)" != "$(readlink -f "$want")" ]; then
    ${sudo:-} update-alternatives --set "$lib-$arch" "$want" >/dev/null
  fi
done

[ "${1:-}" = --packages-only ] && exit 0

werror=OFF
[ -n "${CI:-}" ] && werror=ON
launcher=()
if command -v ccache >/dev/null; then
  # A clean clone rebuilds everything (CI does on every stop); with the paths relative to the
  # checkout in ccache's hashes, a clone anywhere on the machine hits the cache.
  export CCACHE_BASEDIR=$root
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DDFGAP_WERROR="$werror" "${launcher[@]}" --log-level=WARNING
cmake --build build -j"$(nproc)"
