#!/usr/bin/env bash
# Fuzzes the model-file loader (model/engine/model_file_fuzz.cc) with libFuzzer under ASan and
# UBSan: builds build-fuzz/ with clang (-DDFGAP_FUZZ=ON), writes a seed corpus of small valid
# files with the Python writer, and runs for SECONDS (default 600) on one core.
# Usage: bash deploy/fuzz.sh [SECONDS]. Crashing inputs land in build-fuzz/artifacts/.
set -euo pipefail
seconds=${1:-600}
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo --log-level=WARNING \
  -DCMAKE_CXX_COMPILER=clang++ -DDFGAP_FUZZ=ON
cmake --build build-fuzz --target dfgap_model_file_fuzz -j2
mkdir -p build-fuzz/corpus build-fuzz/artifacts
/usr/bin/python3 tests/fuzz/make_seeds.py build-fuzz/corpus
nice -n 10 build-fuzz/model/engine/dfgap_model_file_fuzz build-fuzz/corpus \
  -dict=tests/fuzz/model_file.dict -max_len=8192 -max_total_time="$seconds" -print_final_stats=1 \
  -artifact_prefix=build-fuzz/artifacts/
