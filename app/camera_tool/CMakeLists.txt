# dfgap-camera: list cameras, capture from any source into a recording, inspect a recording.
add_executable(dfgap-camera camera_tool_main.cc)
target_link_libraries(dfgap-camera PRIVATE dfgap_camera CLI11::CLI11)
