# Post-training int8 quantization: calibration of activation ranges, per-channel weight
# quantization, per-layer SQNR, and the C++ writer of the int8 model file (docs/quantization.md).
add_library(dfgap_quantize activation_range.cc activation_observer.cc weight_quantization.cc model_writer.cc
            calibrator.cc int8_model.cc calibration_frames.cc float_network.cc)
target_link_libraries(dfgap_quantize PUBLIC dfgap_engine_graph dfgap_camera opencv_imgproc opencv_imgcodecs)

add_executable(dfgap-quantize quantize_main.cc)
target_link_libraries(dfgap-quantize PRIVATE dfgap_quantize CLI11::CLI11)

# model_writer_test runs write_model_case.py (the Python reference writer, /usr/bin/python3).
dfgap_test(quantize_test activation_observer_test.cc weight_quantization_test.cc model_writer_test.cc
           int8_graph_test.cc)
target_link_libraries(quantize_test PRIVATE dfgap_quantize)
