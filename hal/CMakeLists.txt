# Devices only: the PLC interface (register map, Modbus servers) and GPIO lines.
add_subdirectory(plc)
add_subdirectory(gpio)
