# Grasp targets: geometry from part class + pose (no devices, no model).
add_library(dfgap_grasp grasp_target.cc)
target_link_libraries(dfgap_grasp PUBLIC dfgap_dataset Eigen3::Eigen)

if(DFGAP_TESTS)
  dfgap_test(grasp_test grasp_target_test.cc)
  target_link_libraries(grasp_test PRIVATE dfgap_grasp)
endif()

# A part's pose and grasp target as register-map numbers (the application and the PLC demo).
add_library(dfgap_part_record part_record.cc)
target_link_libraries(dfgap_part_record PUBLIC dfgap_grasp dfgap_plc)
