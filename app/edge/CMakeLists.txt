# dfgap-edge: the application (docs/application.md). Configuration, perception, the frame loop
# and its hand-offs, publishing, replay and the CLI.
add_library(dfgap_edge_config toml_reader.cc config.cc)
target_link_libraries(dfgap_edge_config PUBLIC dfgap_plc dfgap_gpio dfgap_camera dfgap_grasp
                      PRIVATE tomlplusplus::tomlplusplus)

add_library(dfgap_edge log.cc slot_pipeline.cc perception.cc publisher.cc loop.cc results_writer.cc plc_interface.cc
            service.cc scoring.cc)
target_link_libraries(dfgap_edge PUBLIC dfgap_edge_config dfgap_engine_graph dfgap_part_record dfgap_eval
                      dfgap_overlay spdlog::spdlog)

add_executable(dfgap-edge edge_main.cc run_command.cc replay_command.cc record_command.cc check_config_command.cc)
target_link_libraries(dfgap-edge PRIVATE dfgap_edge CLI11::CLI11)

dfgap_test(edge_config_test config_test.cc)
target_link_libraries(edge_config_test PRIVATE dfgap_edge_config)
