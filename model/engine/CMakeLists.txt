# The inference engine: tensors, the model file, the arena, kernels, the DFGAP graph.
add_library(dfgap_tensor INTERFACE)
target_link_libraries(dfgap_tensor INTERFACE dfgap_common)
add_subdirectory(ops)
add_subdirectory(detect)
