# Post-training int8 quantization: calibration of activation ranges, per-channel weight
# quantization, and the C++ writer of the int8 model file (docs/quantization.md).
add_library(dfgap_quantize activation_range.cc activation_observer.cc weight_quantization.cc model_writer.cc)
target_link_libraries(dfgap_quantize PUBLIC dfgap_engine_core dfgap_engine_ops)

# model_writer_test runs write_model_case.py (the Python reference writer, /usr/bin/python3).
dfgap_test(quantize_test activation_observer_test.cc weight_quantization_test.cc model_writer_test.cc)
target_link_libraries(quantize_test PRIVATE dfgap_quantize)
