#!/usr/bin/env bash
# The project's test command (README.md): set up, build, run every test; then the arm64 cross
# build, its unit tests under qemu-aarch64 and the arm64 .deb (deploy/test-arm64.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash deploy/setup.sh
ctest --test-dir build --output-on-failure -j2
bash deploy/test-arm64.sh
