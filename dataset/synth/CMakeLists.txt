add_library(dfgap_synth rng.h mesh.cc raster.cc shading.cc articulation.cc parts.cc categories.cc sizes.cc config.cc camera.cc generator.cc)
target_link_libraries(dfgap_synth PUBLIC dfgap_dataset Threads::Threads)

add_executable(dfgap-synth synth_main.cc)
target_link_libraries(dfgap-synth PRIVATE dfgap_synth CLI11::CLI11)

if(DFGAP_TESTS)
  dfgap_test(synth_test raster_test.cc articulation_test.cc generator_test.cc frame_convention_test.cc sizes_test.cc)
  target_link_libraries(synth_test PRIVATE dfgap_synth)

  add_test(NAME synth_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/synth_cli_test.sh $<TARGET_FILE:dfgap-synth>)
  set_tests_properties(synth_cli PROPERTIES LABELS dataset)
endif()
