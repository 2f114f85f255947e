# ctest's check of deploy/no_testing_links.cmake: a product executable that reaches a *_testing
# library through a static library's private link must stop the configure (LINK_TESTING ON),
# and the same project without that link must configure.
cmake_minimum_required(VERSION 3.25)
project(no_testing_links_check LANGUAGES CXX)
include(${CMAKE_CURRENT_LIST_DIR}/../no_testing_links.cmake)
file(WRITE ${CMAKE_BINARY_DIR}/main.cc "int main() { return 0; }\n")
add_library(fixture_testing INTERFACE)
add_library(fixture_core STATIC ${CMAKE_BINARY_DIR}/main.cc)
if(LINK_TESTING)
  target_link_libraries(fixture_core PRIVATE fixture_testing)
endif()
add_executable(dfgap-fixture ${CMAKE_BINARY_DIR}/main.cc)
target_link_libraries(dfgap-fixture PRIVATE fixture_core)
dfgap_check_no_testing_links()
