# dfgap-plc-demo: the register map served with synthetic parts (docs/modbus.md's worked example,
# the Modbus peer tests under tests/plc/ and the GPIO test in the emulated machine).
add_executable(dfgap-plc-demo plc_demo_main.cc synthetic_parts.cc)
target_link_libraries(dfgap-plc-demo PRIVATE dfgap_plc dfgap_gpio dfgap_part_record CLI11::CLI11)
