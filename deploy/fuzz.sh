#!/usr/bin/env bash
# Fuzzes with libFuzzer under ASan and UBSan, one target after another on one core (nice 10):
#   model_file  the model-file loader (model/engine/model_file_fuzz.cc)
#   recording   the recording reader and the RGB conversion (hal/camera/recording_fuzz.cc)
#   modbus      the Modbus TCP and RTU framing and the responder (hal/plc/modbus_request_fuzz.cc)
# Builds build-fuzz/ with clang (-DDFGAP_FUZZ=ON), writes each target's seed corpus of small
# valid inputs with the scripts in tests/fuzz/, and runs each for SECONDS (default 600).
# Usage: bash deploy/fuzz.sh [TARGET|all] [SECONDS] [-- LIBFUZZER-FLAGS...]
#        bash deploy/fuzz.sh SECONDS            (every target, SECONDS each)
# e.g. bash deploy/fuzz.sh modbus 3600 -- -runs=1200000. Corpora grow in build-fuzz/corpus
# (model file), build-fuzz/corpus-recording and build-fuzz/corpus-modbus; crashing inputs land
# in build-fuzz/artifacts/ (the recording's and Modbus's with their target's name in front).
set -euo pipefail
target=all
seconds=600
if [[ $# -gt 0 && $1 != -- ]]; then
  if [[ $1 =~ ^[0-9]+$ ]]; then seconds=$1; else target=$1; fi
  shift
fi
if [[ $# -gt 0 && $1 != -- ]]; then
  seconds=$1
  shift
fi
if [[ $# -gt 0 ]]; then
  [[ $1 == -- ]] || { echo "usage: bash deploy/fuzz.sh [model_file|recording|modbus|all] [SECONDS] [-- FLAGS...]" >&2; exit 2; }
  shift
fi
case $target in
  all) targets=(model_file recording modbus) ;;
  model_file|recording|modbus) targets=("$target") ;;
  *) echo "fuzz.sh: unknown target '$target' (model_file, recording, modbus, all)" >&2; exit 2 ;;
esac
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo --log-level=WARNING \
  -DCMAKE_CXX_COMPILER=clang++ -DDFGAP_FUZZ=ON
mkdir -p build-fuzz/artifacts
for t in "${targets[@]}"; do
  case $t in
    model_file)
      nice -n 10 cmake --build build-fuzz --target dfgap_model_file_fuzz -j2
      mkdir -p build-fuzz/corpus
      /usr/bin/python3 tests/fuzz/make_seeds.py build-fuzz/corpus
      nice -n 10 build-fuzz/model/engine/dfgap_model_file_fuzz build-fuzz/corpus \
        -dict=tests/fuzz/model_file.dict -max_len=8192 -max_total_time="$seconds" -print_final_stats=1 \
        -artifact_prefix=build-fuzz/artifacts/ "$@"
      ;;
    recording)
      nice -n 10 cmake --build build-fuzz --target dfgap_recording_fuzz -j2
      mkdir -p build-fuzz/corpus-recording
      /usr/bin/python3 tests/fuzz/make_recording_seeds.py build-fuzz/corpus-recording
      nice -n 10 build-fuzz/hal/camera/dfgap_recording_fuzz build-fuzz/corpus-recording \
        -dict=tests/fuzz/recording.dict -max_len=8192 -max_total_time="$seconds" -print_final_stats=1 \
        -artifact_prefix=build-fuzz/artifacts/recording- "$@"
      ;;
    modbus)
      nice -n 10 cmake --build build-fuzz --target dfgap_modbus_request_fuzz -j2
      mkdir -p build-fuzz/corpus-modbus
      /usr/bin/python3 tests/fuzz/make_modbus_seeds.py build-fuzz/corpus-modbus
      nice -n 10 build-fuzz/hal/plc/dfgap_modbus_request_fuzz build-fuzz/corpus-modbus \
        -max_len=1024 -max_total_time="$seconds" -print_final_stats=1 \
        -artifact_prefix=build-fuzz/artifacts/modbus- "$@"
      ;;
  esac
done
