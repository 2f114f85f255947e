# The one builder of the DFGAP network's graphs (application, quantizer, benchmark, tests).
add_library(dfgap_engine_network network.cc)
target_link_libraries(dfgap_engine_network PUBLIC dfgap_engine_graph)

if(DFGAP_TESTS)
  dfgap_test(engine_network_test network_test.cc)
  target_link_libraries(engine_network_test PRIVATE dfgap_engine_network dfgap_engine_graph_testing)
endif()
