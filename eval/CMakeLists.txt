add_library(dfgap_eval rle.cc prediction.cc metrics.cc evaluator.cc report.cc pr_curve.cc)
target_link_libraries(dfgap_eval PUBLIC dfgap_dataset opencv_imgproc opencv_imgcodecs
                      nlohmann_json::nlohmann_json)

add_executable(dfgap-eval eval_main.cc)
target_link_libraries(dfgap-eval PRIVATE dfgap_eval CLI11::CLI11)

if(DFGAP_TESTS)
  dfgap_test(eval_test rle_test.cc prediction_test.cc metrics_test.cc evaluator_test.cc report_test.cc pr_curve_test.cc
             cli_test.cc)
  target_link_libraries(eval_test PRIVATE dfgap_eval)
  target_compile_definitions(eval_test PRIVATE DFGAP_EVAL_BIN="$<TARGET_FILE:dfgap-eval>")
  add_dependencies(eval_test dfgap-eval)
endif()

include(overlay.cmake)

