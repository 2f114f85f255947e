# Detection and pose-geometry kernels: anchors, box coding, NMS, RoIAlign, mask pasting, the
# mixture density map, part crops, keypoint sampling and encoding, Gram-Schmidt.
add_library(dfgap_detect
  anchors.cc box_coder.cc nms.cc proposals.cc roi_align.cc paste_mask.cc mixture_map.cc
  part_crop.cc affine_crop.cc crop_geometry.cc keypoint_sample.cc keypoint_encoding.cc gram_schmidt.cc mask_head.cc)
target_include_directories(dfgap_detect PUBLIC ${CMAKE_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(dfgap_detect PUBLIC dfgap_tensor PRIVATE opencv_core opencv_imgproc)

if(DFGAP_TESTS)
  # Fixtures: tests/fixtures/engine/detect/*.npz, written by make_fixtures.py from torch /
  # torchvision and the reference model.
  dfgap_test(engine_detect_test
    anchors_test.cc box_coder_test.cc nms_test.cc proposals_test.cc roi_align_test.cc
    paste_mask_test.cc mixture_map_test.cc part_crop_test.cc affine_crop_test.cc crop_geometry_test.cc keypoint_sample_test.cc
    keypoint_encoding_test.cc gram_schmidt_test.cc mask_head_test.cc)
  target_link_libraries(engine_detect_test PRIVATE dfgap_detect dfgap_dataset)
endif()

# The XNNPACK variants, each tested against the reference kernel above.
add_library(dfgap_detect_xnnpack xnnpack/mask_head.cc)
target_link_libraries(dfgap_detect_xnnpack PUBLIC dfgap_detect dfgap_engine_xnnpack)
if(DFGAP_TESTS)
  dfgap_test(engine_detect_xnnpack_test xnnpack/mask_head_test.cc ${CMAKE_SOURCE_DIR}/model/engine/ops/xnnpack/test_pools.cc)
  target_link_libraries(engine_detect_xnnpack_test PRIVATE dfgap_detect_xnnpack)

  # The committed fixtures are what make_fixtures.py writes with the installed torch/torchvision.
  add_test(NAME python_detect_fixtures
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_fixtures.py --check)
  set_tests_properties(python_detect_fixtures PROPERTIES ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
