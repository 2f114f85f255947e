# Post-training int8 quantization: calibration of activation ranges, per-channel weight
# quantization, per-layer SQNR, and the C++ writer of the int8 model file (docs/quantization.md).
add_library(dfgap_quantize activation_range.cc activation_observer.cc weight_quantization.cc model_writer.cc
            calibrator.cc int8_model.cc calibration_frames.cc float_network.cc pose_network.cc part_frames.cc)
target_link_libraries(dfgap_quantize PUBLIC dfgap_engine_network dfgap_dataset dfgap_camera opencv_imgproc opencv_imgcodecs)

add_executable(dfgap-quantize quantize_main.cc)
target_link_libraries(dfgap-quantize PRIVATE dfgap_quantize CLI11::CLI11)

if(DFGAP_TESTS)
  # model_writer_test runs write_model_case.py (the Python reference writer, /usr/bin/python3).
  dfgap_test(quantize_test activation_observer_test.cc weight_quantization_test.cc model_writer_test.cc
             int8_graph_test.cc part_frames_test.cc)
  target_link_libraries(quantize_test PRIVATE dfgap_quantize)

  # The pose stage quantized (calibrated on a fixture split's ground-truth parts) against the float
  # stage on the golden crops, and its runs allocating nothing: its own binary, since it counts
  # every heap call of the process (common/malloc_counter.h); the golden crops come from
  # model/engine/graph's GraphGolden fixture.
  add_executable(quantize_pose_int8_test pose_int8_test.cc)
  target_link_libraries(quantize_pose_int8_test PRIVATE GTest::gtest_main dfgap_quantize dfgap_engine_graph_testing)
  dfgap_discover_tests(quantize_pose_int8_test FIXTURES_REQUIRED graph_golden)
endif()
