# The engine's operator kernels: plain reference kernels (the oracle, and the float path until the
# quantizer lands) and XNNPACK kernels checked against them.
add_library(dfgap_engine_ops check.cc conv2d.cc linear.cc quantized.cc normalization.cc activation.cc
            attention.cc channel_roll.cc resize.cc pool.cc elementwise.cc convert.cc)
target_include_directories(dfgap_engine_ops PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dfgap_engine_ops PUBLIC dfgap_tensor m PRIVATE Eigen3::Eigen)

# Debian's libxnnpack-dev and libpthreadpool-dev ship neither CMake nor pkg-config files.
find_path(XNNPACK_INCLUDE_DIR xnnpack.h REQUIRED)
find_library(XNNPACK_LIBRARY XNNPACK REQUIRED)
find_library(PTHREADPOOL_LIBRARY pthreadpool REQUIRED)

add_library(dfgap_engine_xnnpack xnnpack/thread_pool.cc xnnpack/operator.cc xnnpack/conv2d.cc
            xnnpack/linear.cc xnnpack/activation.cc xnnpack/elementwise.cc xnnpack/pool.cc
            xnnpack/resize.cc xnnpack/convert.cc)
target_include_directories(dfgap_engine_xnnpack SYSTEM PUBLIC ${XNNPACK_INCLUDE_DIR})
target_link_libraries(dfgap_engine_xnnpack PUBLIC dfgap_engine_ops ${XNNPACK_LIBRARY} ${PTHREADPOOL_LIBRARY}
                      Threads::Threads)

if(DFGAP_TESTS)
  add_library(dfgap_engine_ops_testing STATIC test_util.cc)
  target_link_libraries(dfgap_engine_ops_testing PUBLIC dfgap_engine_ops dfgap_dataset GTest::gtest)

  dfgap_test(engine_ops_reference_test conv2d_test.cc linear_test.cc quantized_test.cc
             normalization_test.cc activation_test.cc attention_test.cc channel_roll_test.cc
             resize_test.cc pool_test.cc elementwise_test.cc convert_test.cc)
  target_link_libraries(engine_ops_reference_test PRIVATE dfgap_engine_ops_testing dfgap_engine_core)

  dfgap_test(engine_ops_xnnpack_test xnnpack/test_pools.cc xnnpack/thread_pool_test.cc
             xnnpack/conv2d_test.cc xnnpack/linear_test.cc xnnpack/activation_test.cc
             xnnpack/elementwise_test.cc xnnpack/pool_test.cc xnnpack/resize_test.cc
             xnnpack/convert_test.cc)
  target_link_libraries(engine_ops_xnnpack_test PRIVATE dfgap_engine_ops_testing dfgap_engine_xnnpack)

  # Its own binary: it replaces malloc for the whole process to count allocations.
  dfgap_test(engine_ops_no_allocation_test xnnpack/no_allocation_test.cc)
  target_link_libraries(engine_ops_no_allocation_test PRIVATE dfgap_engine_ops_testing dfgap_engine_xnnpack)
endif()
