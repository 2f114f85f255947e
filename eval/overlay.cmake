# The overlay visualizer: included from eval/CMakeLists.txt (include(overlay.cmake)).
add_library(dfgap_overlay ${CMAKE_CURRENT_LIST_DIR}/overlay.cc)
target_link_libraries(dfgap_overlay PUBLIC dfgap_dataset opencv_imgproc opencv_imgcodecs)

add_executable(dfgap-viz ${CMAKE_CURRENT_LIST_DIR}/viz_main.cc)
target_link_libraries(dfgap-viz PRIVATE dfgap_overlay dfgap_eval CLI11::CLI11)

if(DFGAP_TESTS)
  dfgap_test(overlay_test ${CMAKE_CURRENT_LIST_DIR}/overlay_test.cc)
  target_link_libraries(overlay_test PRIVATE dfgap_overlay)

  add_test(NAME viz_cli
           COMMAND bash ${CMAKE_SOURCE_DIR}/tests/viz_cli_test.sh $<TARGET_FILE:dfgap-eval>
                   $<TARGET_FILE:dfgap-viz> ${CMAKE_SOURCE_DIR}/tests/fixtures/tiny)
endif()
