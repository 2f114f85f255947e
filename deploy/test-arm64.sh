#!/usr/bin/env bash
# The arm64 cross build and its tests under qemu-aarch64 (deploy/test.sh runs it after the native
# tests; docs/deployment.md#arm64-build): the sysroot (deploy/arm64-sysroot.sh, cached), a
# configure of build-arm64/ with deploy/aarch64-linux-gnu.cmake, the product's programs and the
# unit tests of common/, model/ and hal/, then those tests through ctest, each arm64 binary
# under qemu-aarch64. Warnings are errors, as in the native build. Needs deploy/setup.sh --all's packages.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.0f", b - a }'; }
t_start=$(now)

sysroot=$(bash deploy/arm64-sysroot.sh | tail -1)

launcher=()
if command -v ccache >/dev/null; then
  # Paths relative to the checkout in ccache's hashes, so clean clones elsewhere hit the cache.
  export CCACHE_BASEDIR=$root
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
t=$(now)
# The build sees the sysroot as build-arm64/sysroot: one path inside the checkout whatever the
# sysroot's cache key, so ccache (paths relative to the checkout) hits across clones and across
# sysroots whose headers did not change (its direct mode checks every header's contents).
# pkg-config's include and library flags are split at spaces, so a checkout whose path has one
# uses the cached sysroot's own path (ccache then hits only while the sysroot's key is the same).
mkdir -p build-arm64
ln -sfn "$sysroot" build-arm64/sysroot
build_sysroot=$root/build-arm64/sysroot
case "$root" in *[[:space:]]*) build_sysroot=$sysroot ;; esac
case "$build_sysroot" in *[[:space:]]*) echo "test-arm64: the sysroot's path has a space: $build_sysroot (set DFGAP_SYSROOT_CACHE)" >&2; exit 1 ;; esac
cmake -S . -B build-arm64 -G Ninja --toolchain deploy/aarch64-linux-gnu.cmake -DDFGAP_SYSROOT="$build_sysroot" \
  -DCMAKE_BUILD_TYPE=Release -DDFGAP_WERROR=ON "${launcher[@]}" --log-level=WARNING
# The programs that ship, and the test binaries of the layers tested here (tests-<layer>).
cmake --build build-arm64 -j"$(nproc)" --target dfgap-edge dfgap-plc-demo dfgap-camera dfgap-model-info \
  tests-common tests-model tests-hal
echo "test-arm64: build $(since "$t") s"

# The arm64 .deb (deploy/packaging.cmake; its Depends from the sysroot through
# deploy/cross-shlibdeps/). CPack lets dpkg-shlibdeps skip a library it has no information for,
# so each library dfgap-edge needs is checked here to have its package in Depends.
t=$(now)
rm -f build-arm64/dfgap-edge_*_arm64.deb
cmake --build build-arm64 --target deb >/dev/null
deb=$(ls build-arm64/dfgap-edge_*_arm64.deb)
[ "$(dpkg-deb -f "$deb" Architecture)" = arm64 ] || { echo "test-arm64: $deb is not arm64" >&2; exit 1; }
depends=$(dpkg-deb -f "$deb" Depends)
depends_names=$(sed -e 's/ *([^)]*)//g' -e 's/ *[,|] */\n/g' <<<"$depends")
for soname in $(aarch64-linux-gnu-readelf -d build-arm64/app/edge/dfgap-edge | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'); do
  owner=$(DFGAP_SYSROOT=$sysroot deploy/cross-shlibdeps/dpkg-query --search -- \
    "$sysroot/usr/lib/aarch64-linux-gnu/$soname" "$sysroot/lib/aarch64-linux-gnu/$soname" "$sysroot/lib/$soname" \
    2>/dev/null | sed -n '1s/:.*//p' || true)
  [ -n "$owner" ] || { echo "test-arm64: no sysroot package has $soname (needed by dfgap-edge)" >&2; exit 1; }
  # The package or a name it provides (libspdlog1.10's shlibs name libspdlog1.10-fmt9).
  names=$(DFGAP_SYSROOT=$sysroot deploy/cross-shlibdeps/dpkg-query -W -f '${Package},${Provides}\n' "$owner" |
    sed -e 's/ *([^)]*)//g' -e 's/, */\n/g' -e 's/,/\n/g' | sed '/^$/d')
  found=""
  for name in $names; do
    grep -qxF "$name" <<<"$depends_names" && found=$name
  done
  [ -n "$found" ] || { echo "test-arm64: $deb: Depends lacks $owner ($soname): $depends" >&2; exit 1; }
done
echo "test-arm64: $deb ($(since "$t") s): Depends: $depends"

# Every case of those layers (ctest labels) except the float ones that take minutes under qemu
# (measured: docs/deployment.md#arm64-build).
excluded=(
  # The segmentation stage's arena allocating nothing over repeated runs: 588 s (XNNPACK) and
  # 215 s (reference kernels). Every XNNPACK operator's 100 runs allocating nothing
  # (NoAllocation.HundredRunsOfEveryOperatorAllocateNothing, 10 s) and the pose stage's runs on
  # the reference kernels (19 s) stay.
  '^GraphNoAllocation\.RepeatedRuns'
  # The pose stage's repeated runs on XNNPACK allocating nothing: 135 s.
  '^GraphPoseNoAllocation\.RepeatedRunsWithXnnpackAllocateNothing$'
  # The float segmentation stage on the reference kernels (against torch's golden tensors, and
  # its arena reuse), 28-73 s each, 394 s together: portable C++ that the native suite checks
  # against the same tensors. Their XNNPACK twins (GraphSegmentationXnnpack.*,
  # GraphDetectionXnnpack.*: arm64's NEON micro-kernels, the path that ships) run.
  '^GraphSegmentation\.' '^GraphDetection\.'
  # The float pose stage over every live part count on the reference kernels: 81 s.
  '^GraphPose\.RunsOnlyTheLiveParts$'
)
t=$(now)
exclude_args=()
((${#excluded[@]})) && exclude_args=(-E "$(IFS='|'; echo "${excluded[*]}")")
ctest --test-dir build-arm64 -L '^(common|model|hal)$' "${exclude_args[@]}" --output-on-failure -j2
echo "test-arm64: tests under qemu-aarch64 $(since "$t") s; all $(since "$t_start") s"
