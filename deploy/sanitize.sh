#!/usr/bin/env bash
# The C++ under the sanitizers, part of the test command (deploy/test.sh; times in README.md):
#   build-asan: AddressSanitizer, LeakSanitizer and UndefinedBehaviorSanitizer over every
#     GoogleTest case (the ctest labels of the layers), any report failing its test;
#   build-tsan: ThreadSanitizer over the threaded code: the latest-value hand-off, the edge
#     loop's three threads (the slot pipeline, the service's health check on the real loop), and
#     the programs under their real peers: dfgap-edge's loop with a pymodbus client and SIGTERM
#     (tests/edge), the Modbus TCP and RTU servers' threads under pymodbus and mbpoll (tests/plc).
# Not here: the emulated-machine and boot tests (the guest runs the release binary; qemu's own
# time is the cost, not the code), the Python model tests (no C++), the service and package
# tests (the release .deb). Both builds go through ccache like the main one. Needs
# deploy/setup.sh --all's packages (deploy/test.sh installs them first).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.0f", b - a }'; }

launcher=()
if command -v ccache >/dev/null; then
  # Relative paths in the hashes, and (these builds have -g) not the build's directory either,
  # so a clean clone anywhere on the machine hits the cache; gdb then shows the first clone's paths.
  export CCACHE_BASEDIR=$root CCACHE_NOHASHDIR=1
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
# Warnings are the release build's to enforce: with the sanitizers GCC 12 warns falsely inside
# libstdc++ (std::regex, std::function: maybe-uninitialized).
werror=OFF
layers='^(common|dataset|eval|model|hal|quantize|app|tests)$'

# -O1 -g1 (line tables: the reports name file and line) and the test binaries' own sources at
# -O0 (DFGAP_TEST_COMPILE_OPTIONS): instrumented code at -O2 -g took twice as long to compile
# (app/edge/replay_command.cc under ASan + UBSan: 42 s at -O2 -g, 20 s at -O1 -g1; a graph test
# 24 s at -O2 -g, 9 s at -O0 -g1), and the cases' time is in the code under test.
configure() {  # DIR FLAGS
  cmake -S . -B "$1" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDFGAP_WERROR="$werror" "${launcher[@]}" \
    --log-level=WARNING -DCMAKE_CXX_FLAGS="$2" -DCMAKE_C_FLAGS="$2" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
    -DDFGAP_TEST_COMPILE_OPTIONS="-O0" \
    -DCMAKE_EXE_LINKER_FLAGS="$2" -DCMAKE_SHARED_LINKER_FLAGS="$2"
}

t=$(now)
configure build-asan '-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined'
# What the selected cases run: every layer's GoogleTest binaries (the tests-<layer> targets) and
# the generator that synth_cli drives; not the other programs, which no case here runs.
cmake --build build-asan -j"$(nproc)" --target tests-common tests-dataset tests-eval tests-model tests-hal \
  tests-quantize tests-app tests-tests dfgap-synth
echo "sanitize: asan build $(since "$t") s"
t=$(now)
# Left out, each a whole network on the plain reference kernels that takes 35-150 s under ASan
# (measured: README.md): the same graph builders run in their XNNPACK twins here, and the
# reference kernels under ASan in engine_ops_reference_test; Int8Model.SameInputsSameBytes runs
# the calibration twice to compare bytes, which the release suite checks.
asan_excluded='^(GraphSegmentation\.|GraphDetection\.|Int8Graph\.CloseToFloatOnReferenceKernels$|Int8Model\.SameInputsSameBytes$)'
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan -j2 -L "$layers" -E "$asan_excluded" --output-on-failure
echo "sanitize: asan tests $(since "$t") s"

t=$(now)
configure build-tsan '-fsanitize=thread -fno-omit-frame-pointer'
cmake --build build-tsan -j"$(nproc)" --target common_test edge_slot_pipeline_test edge_service_health_test \
  dfgap-edge dfgap-plc-demo dfgap-eval
echo "sanitize: tsan build $(since "$t") s"
t=$(now)
# XNNPACK's pool is pthreadpool, uninstrumented: its hand-offs are invisible to TSan. The loop's
# threads are ours; the model runs on one thread here (the configs' xnnpack threads = 1).
# DFGAP_TIME_SCALE: the Python peers wait longer for a server slowed by TSan (tests/plc/peer.py).
DFGAP_TIME_SCALE=10 TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions='$root/deploy/tsan.supp'" \
  ctest --test-dir build-tsan -j2 --output-on-failure \
  -R '^(LatestSlot\..*|SlotPipeline\..*|ServiceHealth\..*|ServiceNotifier\..*|edge_end_to_end|plc_modbus_tcp|plc_modbus_rtu)$'
echo "sanitize: tsan tests $(since "$t") s"
