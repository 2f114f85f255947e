#!/usr/bin/env bash
# The arm64 cross build and its tests under qemu-aarch64 (deploy/test.sh runs it after the native
# tests; docs/deployment.md#arm64-build): the sysroot (deploy/arm64-sysroot.sh, cached), a
# configure of build-arm64/ with deploy/aarch64-linux-gnu.cmake, the product's programs and the
# unit tests of common/, model/ and hal/, then those tests through ctest, each arm64 binary
# under qemu-aarch64. Warnings are errors when CI is set. Needs deploy/setup.sh's packages.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.0f", b - a }'; }
t_start=$(now)

sysroot=$(bash deploy/arm64-sysroot.sh | tail -1)

werror=OFF
[ -n "${CI:-}" ] && werror=ON
launcher=()
if command -v ccache >/dev/null; then
  # Paths relative to the checkout in ccache's hashes, so clean clones elsewhere hit the cache.
  export CCACHE_BASEDIR=$root
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
t=$(now)
cmake -S . -B build-arm64 -G Ninja --toolchain deploy/aarch64-linux-gnu.cmake -DDFGAP_SYSROOT="$sysroot" \
  -DCMAKE_BUILD_TYPE=Release -DDFGAP_WERROR="$werror" "${launcher[@]}" --log-level=WARNING
# The programs that ship, and the test binaries of the layers tested here (tests-<layer>).
cmake --build build-arm64 -j"$(nproc)" --target dfgap-edge dfgap-plc-demo dfgap-camera dfgap-model-info \
  tests-common tests-model tests-hal
echo "test-arm64: build $(since "$t") s"

# Every case of those layers (ctest labels) except the float ones that take minutes under qemu
# (measured: docs/deployment.md#arm64-build).
excluded=(
)
t=$(now)
exclude_args=()
((${#excluded[@]})) && exclude_args=(-E "$(IFS='|'; echo "${excluded[*]}")")
ctest --test-dir build-arm64 -L '^(common|model|hal)$' "${exclude_args[@]}" --output-on-failure -j2
echo "test-arm64: tests under qemu-aarch64 $(since "$t") s; all $(since "$t_start") s"
