# dfgap-bench: the engine's per-stage frame time with OpenCV DNN in-process; run.sh adds the
# PyTorch and ONNX Runtime peers (docs/performance.md).
add_library(dfgap_bench STATIC stages.cc timing.cc frame.cc opencv_peer.cc)
target_link_libraries(dfgap_bench PUBLIC dfgap_engine_graph opencv_core opencv_dnn nlohmann_json::nlohmann_json)

# The graphs come from the product's builder (network/network.h), so the stages its layers add
# appear here without a change.
add_executable(dfgap-bench bench_main.cc)
target_link_libraries(dfgap-bench PRIVATE dfgap_bench dfgap_engine_network CLI11::CLI11)

if(DFGAP_TESTS)
  dfgap_test(bench_stages_test stages_test.cc)
  target_link_libraries(bench_stages_test PRIVATE dfgap_bench dfgap_engine_graph_testing)

  # The tool itself, one frame on the shipped model with the OpenCV peer on a fresh export: exit
  # status 0 and a well-formed table (check_table.py). Not a timing test: nothing is compared to a time.
  add_test(NAME BenchToolOneFrame
           COMMAND /bin/bash ${CMAKE_CURRENT_SOURCE_DIR}/smoke_test.sh $<TARGET_FILE:dfgap-bench>
                   ${CMAKE_CURRENT_BINARY_DIR}/smoke)
  set_tests_properties(BenchToolOneFrame PROPERTIES ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;OMP_NUM_THREADS=1"
                       WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} TIMEOUT 600)
endif()
