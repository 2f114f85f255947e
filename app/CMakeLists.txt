add_subdirectory(grasp)
add_subdirectory(plc_demo)
add_subdirectory(camera_tool)
add_subdirectory(edge)
