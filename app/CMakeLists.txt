add_subdirectory(grasp)
add_subdirectory(plc_demo)
