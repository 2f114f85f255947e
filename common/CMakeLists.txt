add_library(dfgap_common INTERFACE)
target_include_directories(dfgap_common INTERFACE ${CMAKE_SOURCE_DIR})
target_link_libraries(dfgap_common INTERFACE nlohmann_json::nlohmann_json Eigen3::Eigen ZLIB::ZLIB)

if(DFGAP_TESTS)
  dfgap_test(common_test latest_slot_test.cc unique_fd_test.cc)
  target_link_libraries(common_test PRIVATE dfgap_common Threads::Threads)
endif()
