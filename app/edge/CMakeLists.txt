# dfgap-edge: the application (docs/application.md). Configuration, perception, the frame loop
# and its hand-offs, publishing, replay and the CLI.
add_library(dfgap_edge_config toml_reader.cc config.cc)
target_link_libraries(dfgap_edge_config PUBLIC dfgap_plc dfgap_gpio dfgap_camera dfgap_grasp
                      PRIVATE tomlplusplus::tomlplusplus)

dfgap_test(edge_config_test config_test.cc)
target_link_libraries(edge_config_test PRIVATE dfgap_edge_config)
