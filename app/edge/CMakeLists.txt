# dfgap-edge: the application (docs/application.md). Configuration, perception, the frame loop
# and its hand-offs, publishing, replay and the CLI.
add_library(dfgap_edge_config toml_reader.cc config.cc)
target_link_libraries(dfgap_edge_config PUBLIC dfgap_plc dfgap_gpio dfgap_camera dfgap_grasp
                      PRIVATE tomlplusplus::tomlplusplus)

# The status page: cpp-httplib (header-only) in status_server.cc alone; its JPEGs through libjpeg-turbo.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(EDGE_TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)

add_library(dfgap_edge area_resize.cc log.cc slot_pipeline.cc perception.cc publisher.cc loop.cc results_writer.cc plc_interface.cc
            service.cc scoring.cc service_health.cc service_notifier.cc
            stage_histograms.cc status_feed.cc recent_log.cc jpeg_encoder.cc status_render.cc status_report.cc
            prometheus_text.cc status_page_html.cc status_server.cc status_page_start.cc)
target_link_libraries(dfgap_edge PUBLIC dfgap_edge_config dfgap_engine_network dfgap_part_record dfgap_eval
                      dfgap_overlay spdlog::spdlog PRIVATE PkgConfig::LIBSYSTEMD PkgConfig::HTTPLIB
                      PkgConfig::EDGE_TURBOJPEG)

add_executable(dfgap-edge edge_main.cc run_command.cc replay_command.cc record_command.cc check_config_command.cc
               command_setup.cc)
target_link_libraries(dfgap-edge PRIVATE dfgap_edge CLI11::CLI11)

# The shipped views as a raw recording, for the benches and tests below (not the product).
add_library(dfgap_edge_fixture fixture_recording.cc)
target_link_libraries(dfgap_edge_fixture PUBLIC dfgap_common PRIVATE dfgap_camera opencv_core opencv_imgproc opencv_imgcodecs)

# systemd's end of the notify socket, for the benches and tests below that run the health check.
add_library(dfgap_notify_listener notify_listener.cc)
target_link_libraries(dfgap_notify_listener PUBLIC dfgap_common)

# The loop's overhead beyond inference as a ratio of the frame time (Google Benchmark; a tool,
# not a timed test): build/app/edge/dfgap-edge-bench [--frames N] [--threads T].
add_executable(dfgap-edge-bench loop_benchmark.cc)
target_link_libraries(dfgap-edge-bench PRIVATE dfgap_edge dfgap_edge_fixture benchmark::benchmark PkgConfig::HTTPLIB)

# The loop over many frames with the PLC and a browser polling: heap calls after warm-up,
# resident memory samples, the PLC's reads answered (a bench, #19's soak):
# build/app/edge/dfgap-edge-soak [--soak-frames 10000]. It counts heap calls (malloc_counter.h).
add_executable(dfgap-edge-soak loop_soak.cc)
target_link_libraries(dfgap-edge-soak PRIVATE dfgap_edge dfgap_edge_fixture dfgap_notify_listener CLI11::CLI11
                      PkgConfig::HTTPLIB)

if(DFGAP_TESTS)
  dfgap_test(edge_config_test config_test.cc)
  target_link_libraries(edge_config_test PRIVATE dfgap_edge_config)

  # End to end with real peers (tests/edge/test_edge.py): replay of the shipped views scored by
  # dfgap-eval, determinism, a pymodbus client reading the running loop's results, SIGTERM.
  add_test(NAME edge_end_to_end COMMAND /usr/bin/python3 -m unittest -v test_edge
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/edge)
  set_tests_properties(edge_end_to_end PROPERTIES TIMEOUT 900
    ENVIRONMENT "DFGAP_EDGE=$<TARGET_FILE:dfgap-edge>;DFGAP_EVAL=$<TARGET_FILE:dfgap-eval>;DFGAP_SOURCE_DIR=${CMAKE_SOURCE_DIR};DFGAP_INSTALLED_CONFIG=${CMAKE_BINARY_DIR}/deploy/dfgap-edge.toml;PYTHONDONTWRITEBYTECODE=1;OMP_NUM_THREADS=1")

  # The status page in headless Chromium against a held replay and a running loop, /metrics parsed by
  # prometheus_client, the Modbus counter moved by pymodbus (tests/edge/test_status_page.py).
  add_test(NAME edge_status_page COMMAND /usr/bin/python3 -m unittest -v test_status_page
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/edge)
  set_tests_properties(edge_status_page PROPERTIES TIMEOUT 900
    ENVIRONMENT "DFGAP_EDGE=$<TARGET_FILE:dfgap-edge>;DFGAP_SOURCE_DIR=${CMAKE_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1;OMP_NUM_THREADS=1")

  # The soak bench on a few frames: it runs, its loop makes no heap call after warm-up, every PLC
  # read is answered (resident memory is judged by the 10,000-frame run, not here). Not under the
  # sanitizers, which own malloc: it cannot count there (label bench, not app).
  add_test(NAME edge_soak_smoke COMMAND dfgap-edge-soak --soak-frames 24 --warmup 4 --sample-every 8
           --max-rss-growth-kib 262144 --source-dir ${CMAKE_SOURCE_DIR})
  set_tests_properties(edge_soak_smoke PROPERTIES TIMEOUT 600 LABELS bench PASS_REGULAR_EXPRESSION "soak: passed")

  # Its own binary: it replaces malloc for the whole process to count allocations.
  dfgap_test(edge_loop_no_allocation_test loop_no_allocation_test.cc)
  target_link_libraries(edge_loop_no_allocation_test PRIVATE dfgap_edge dfgap_edge_fixture dfgap_notify_listener
                        PkgConfig::HTTPLIB)

  # The status page's parts and its server through a real HTTP client; its own binary (malloc_counter.h).
  dfgap_test(edge_status_server_test status_server_test.cc)
  target_link_libraries(edge_status_server_test PRIVATE dfgap_edge PkgConfig::HTTPLIB PkgConfig::EDGE_TURBOJPEG)

  dfgap_test(edge_area_resize_test area_resize_test.cc)
  target_link_libraries(edge_area_resize_test PRIVATE dfgap_edge)

  dfgap_test(edge_slot_pipeline_test slot_pipeline_test.cc log_test.cc)
  target_link_libraries(edge_slot_pipeline_test PRIVATE dfgap_edge)
  dfgap_test(edge_publish_test publisher_test.cc results_writer_test.cc)
  target_link_libraries(edge_publish_test PRIVATE dfgap_edge)

  # The health check on the real loop and model against a real notify socket: keep-alives stop while
  # a paced recording's camera is silent and come back with its frames.
  dfgap_test(edge_service_health_test service_health_test.cc service_notifier_test.cc)
  target_link_libraries(edge_service_health_test PRIVATE dfgap_edge dfgap_notify_listener)
endif()
