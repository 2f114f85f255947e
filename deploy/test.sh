#!/usr/bin/env bash
# The project's test command (README.md): set up, build, run every test.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash deploy/setup.sh
ctest --test-dir build --output-on-failure -j2
