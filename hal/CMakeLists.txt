# Devices only: the PLC interface (register map, Modbus servers), GPIO lines, the camera sources.
add_subdirectory(plc)
add_subdirectory(gpio)
add_subdirectory(camera)
