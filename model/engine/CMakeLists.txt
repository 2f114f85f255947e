# The inference engine: tensors, the model file, the arena, kernels, the DFGAP graph.
add_library(dfgap_tensor INTERFACE)
target_link_libraries(dfgap_tensor INTERFACE dfgap_common)

# What the graph is built on: the checked model file, its weights as the kernels read them, and
# the planned activation arena (docs/engine.md).
set(DFGAP_ENGINE_CORE_SOURCES
    file_bytes.cc strict_json.cc python_format.cc model_file.cc
    weight_layout.cc weight_block.cc batch_norm_fold.cc arena_planner.cc arena.cc)
add_library(dfgap_engine_core ${DFGAP_ENGINE_CORE_SOURCES})
target_link_libraries(dfgap_engine_core PUBLIC dfgap_tensor)

add_executable(dfgap-model-info model_info_main.cc)
target_link_libraries(dfgap-model-info PRIVATE dfgap_engine_core CLI11::CLI11)

if(DFGAP_TESTS)
  # model_file_test runs model_file_cases.py (Debian's /usr/bin/python3 and the real Python
  # reader and writer) to compare both readers on the same damaged files.
  dfgap_test(engine_core_test model_file_test.cc weight_block_test.cc batch_norm_fold_test.cc
             arena_planner_test.cc arena_test.cc)
  target_link_libraries(engine_core_test PRIVATE dfgap_engine_core)
endif()

# The model-file loader under libFuzzer, ASan and UBSan (DFGAP_FUZZ, the top-level CMakeLists).
# The loader's sources are compiled into the target itself so that they carry the fuzzer's
# coverage instrumentation.
if(DFGAP_FUZZ)
  add_executable(dfgap_model_file_fuzz model_file_fuzz.cc ${DFGAP_ENGINE_CORE_SOURCES})
  target_compile_options(dfgap_model_file_fuzz PRIVATE ${DFGAP_FUZZ_FLAGS})
  target_link_options(dfgap_model_file_fuzz PRIVATE ${DFGAP_FUZZ_FLAGS})
  target_link_libraries(dfgap_model_file_fuzz PRIVATE dfgap_tensor)
endif()

add_subdirectory(ops)
add_subdirectory(detect)
add_subdirectory(graph)
add_subdirectory(network)
