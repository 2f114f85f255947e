#!/usr/bin/env bash
# The C++ tests under AddressSanitizer, LeakSanitizer and UndefinedBehaviorSanitizer, in
# build-asan/ (about 10 minutes from scratch on 2 cores; not part of .ci/run).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash deploy/setup.sh
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo --log-level=WARNING \
  -DCMAKE_CXX_FLAGS='-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined'
cmake --build build-asan -j"$(nproc)"
ASAN_OPTIONS=detect_leaks=1 ctest --test-dir build-asan -j2 -E python --output-on-failure
