#!/usr/bin/env bash
# The project's test command (README.md): set up (the build's packages and the tests'), build,
# run every test; then the arm64 cross build, its unit tests under qemu-aarch64 and the arm64 .deb
# (deploy/test-arm64.sh); then the C++ tests under ASan + UBSan and the threaded ones under TSan
# (deploy/sanitize.sh). The arm64 sysroot (downloads and unpacking, minutes on a fresh machine) is
# made beside the native build and tests. Each part's wall time is printed at the end.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
now() { date +%s; }
t0=$(now)
bash deploy/setup.sh --all --packages-only
mkdir -p build-arm64
bash deploy/arm64-sysroot.sh > build-arm64/sysroot.log 2>&1 &
sysroot_job=$!
bash deploy/setup.sh
t1=$(now)
ctest --test-dir build --output-on-failure -j2
t2=$(now)
wait "$sysroot_job" || { cat build-arm64/sysroot.log; exit 1; }
tail -2 build-arm64/sysroot.log
bash deploy/test-arm64.sh
t3=$(now)
bash deploy/sanitize.sh
t4=$(now)
echo "test: set-up and build $((t1 - t0)) s, tests $((t2 - t1)) s, arm64 $((t3 - t2)) s, sanitizers $((t4 - t3)) s, total $((t4 - t0)) s"
