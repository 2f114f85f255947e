# The DFGAP graph assembled from the engine's pieces: weights by state_dict name, batch norms
# folded at setup, one planned arena, the reference kernels per step.
add_library(dfgap_engine_graph graph.cc backend.cc layers.cc int8_layer.cc rolling_unet.cc mixture.cc segmentation.cc rpn.cc
            live_rows.cc roi_pool.cc box_head.cc mask_head.cc part_masks.cc
            live_parts.cc live_layers.cc vit.cc pose.cc part_crops.cc)
target_link_libraries(dfgap_engine_graph PUBLIC dfgap_engine_core dfgap_engine_ops dfgap_engine_xnnpack dfgap_detect
                      dfgap_detect_xnnpack)

# The golden tensors (4.6 MB for one view, too large to commit) are written at test time by the
# real PyTorch model from the shipped weights, about 10 s on 2 cores.
set(DFGAP_GRAPH_GOLDEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/golden)
if(DFGAP_TESTS)
  add_test(NAME GraphGolden
           COMMAND /usr/bin/python3 -m dfgap.golden --model ${CMAKE_SOURCE_DIR}/model/weights/dfgap-edge.dfgap
                   --split ${CMAKE_SOURCE_DIR}/tests/fixtures/tiny/test-seen --views 1 --parts 2 --other-parts 1
                   --score-threshold 0.01 --out ${DFGAP_GRAPH_GOLDEN_DIR}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/model/train)
  set_tests_properties(GraphGolden PROPERTIES FIXTURES_SETUP graph_golden
                       ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;OMP_NUM_THREADS=1")
endif()

add_library(dfgap_engine_graph_testing STATIC golden.cc test_network.cc pose_test_network.cc)
target_link_libraries(dfgap_engine_graph_testing PUBLIC dfgap_engine_graph dfgap_engine_network)
target_compile_definitions(dfgap_engine_graph_testing PRIVATE
                           DFGAP_GRAPH_GOLDEN_FILE="${DFGAP_GRAPH_GOLDEN_DIR}/golden.dfgm")

if(DFGAP_TESTS)
  function(dfgap_graph_test name)
    add_executable(${name} ${ARGN})
    target_link_libraries(${name} PRIVATE GTest::gtest_main dfgap_engine_graph_testing)
    dfgap_discover_tests(${name} FIXTURES_REQUIRED graph_golden)
  endfunction()

  dfgap_graph_test(engine_graph_test segmentation_test.cc)
  dfgap_graph_test(engine_graph_detection_test detection_test.cc)
  dfgap_test(engine_graph_builder_test graph_test.cc backend_test.cc)
  target_link_libraries(engine_graph_builder_test PRIVATE dfgap_engine_graph_testing)
  # Its own binary: it replaces malloc for the whole process to count allocations.
  dfgap_graph_test(engine_graph_no_allocation_test no_allocation_test.cc)

  # The pose stage (ViT, heads, crop step) against the golden pose.* tensors; its crop test reads
  # the golden view from the dataset.
  dfgap_graph_test(engine_graph_pose_test pose_test.cc)
  target_link_libraries(engine_graph_pose_test PRIVATE dfgap_dataset)
  dfgap_graph_test(engine_graph_pose_no_allocation_test pose_no_allocation_test.cc)
  # The pose stage's int8 live operators against the reference kernels.
  dfgap_test(engine_graph_live_parts_test live_parts_test.cc)
  target_link_libraries(engine_graph_live_parts_test PRIVATE dfgap_engine_graph)
endif()
