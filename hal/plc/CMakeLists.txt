pkg_check_modules(LIBMODBUS REQUIRED IMPORTED_TARGET libmodbus>=3.1.6)

add_library(dfgap_plc register_map.cc plc_handshake.cc address_filter.cc modbus_responder.cc
            modbus_tcp_frame.cc modbus_rtu_frame.cc modbus_tcp_server.cc modbus_rtu_server.cc)
target_link_libraries(dfgap_plc PUBLIC dfgap_common PkgConfig::LIBMODBUS Threads::Threads)
# It parses what arrives from the network: a span or index out of range aborts here rather than
# reading past the register image (modbus_responder_test relies on it).
target_compile_definitions(dfgap_plc PRIVATE _GLIBCXX_ASSERTIONS)

if(DFGAP_TESTS)
  dfgap_test(plc_test register_map_test.cc plc_handshake_test.cc address_filter_test.cc modbus_responder_test.cc
            modbus_tcp_frame_test.cc modbus_rtu_frame_test.cc)
  target_link_libraries(plc_test PRIVATE dfgap_plc)
endif()

# The Modbus request handling under libFuzzer, ASan and UBSan (DFGAP_FUZZ; deploy/fuzz.sh): the
# TCP and RTU framing, the responder and the register image compiled into the target for coverage.
if(DFGAP_FUZZ)
  add_executable(dfgap_modbus_request_fuzz modbus_request_fuzz.cc modbus_tcp_frame.cc modbus_rtu_frame.cc
                 modbus_responder.cc plc_handshake.cc register_map.cc)
  target_compile_options(dfgap_modbus_request_fuzz PRIVATE ${DFGAP_FUZZ_FLAGS})
  target_link_options(dfgap_modbus_request_fuzz PRIVATE ${DFGAP_FUZZ_FLAGS})
  target_compile_definitions(dfgap_modbus_request_fuzz PRIVATE _GLIBCXX_ASSERTIONS)
  target_link_libraries(dfgap_modbus_request_fuzz PRIVATE dfgap_common PkgConfig::LIBMODBUS Threads::Threads)
endif()
