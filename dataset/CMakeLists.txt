add_library(dfgap_dataset gapart.cc npz.cc view.cc)
target_link_libraries(dfgap_dataset PUBLIC dfgap_common opencv_core opencv_imgproc opencv_imgcodecs
                      Eigen3::Eigen PRIVATE PkgConfig::LIBZIP)
target_include_directories(dfgap_dataset PUBLIC ${CMAKE_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})

add_subdirectory(synth)

if(DFGAP_TESTS)
  dfgap_test(dataset_test gapart_test.cc npz_test.cc view_test.cc)
  target_link_libraries(dataset_test PRIVATE dfgap_dataset)
endif()
