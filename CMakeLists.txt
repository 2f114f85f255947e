cmake_minimum_required(VERSION 3.25)
project(dfgap_edge VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DFGAP_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(DFGAP_WERROR)
  add_compile_options(-Werror)
endif()

# Each target's sources compiled in batches of 16 as one unit: the headers (OpenCV, Eigen, spdlog,
# CLI11, GoogleTest) then parse once per batch, not once per file, which is most of a cold build's
# time; a fresh machine's test command builds the tree four times (native, arm64, ASan, TSan).
# Names private to a file stay unique within its target. The cold run's figures: README.md.
option(DFGAP_UNITY_BUILD "Compile each target's sources in batches (faster cold builds)" ON)
set(CMAKE_UNITY_BUILD ${DFGAP_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE 16)
# __FILE__ (GoogleTest's failure lines) relative to the checkout: a batch includes its sources by
# absolute path, and with that path in the preprocessed text ccache would miss for every other
# clone (CI builds a fresh one each time).
add_compile_options(-fmacro-prefix-map=${CMAKE_SOURCE_DIR}/=)

# The libFuzzer targets (the model-file loader, the recording reader, the Modbus request handling)
# under ASan and UBSan; deploy/fuzz.sh configures a clang build with this on. Each target compiles
# the sources it fuzzes itself, so that they carry the fuzzer's coverage instrumentation.
option(DFGAP_FUZZ "Build the libFuzzer targets (needs clang and libFuzzer)" OFF)
if(DFGAP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DFGAP_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(DFGAP_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -g -O1)
endif()

# OpenCV 4 (include/opencv4) from its modules' own Debian packages, libopencv-{core,imgproc,
# imgcodecs,dnn}-dev: its CMake package comes only with libopencv-dev, which pulls every module and
# theirs (VTK, Qt, Mesa: 205 more packages, 130 MB more to download and unpack on a first run).
# One imported target per module, named and linked as OpenCV's own package names them.
find_path(OpenCV_INCLUDE_DIRS opencv2/core/version.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(module core imgproc imgcodecs dnn)
  find_library(OpenCV_${module}_LIBRARY opencv_${module} REQUIRED)
  add_library(opencv_${module} SHARED IMPORTED)
  set_target_properties(opencv_${module} PROPERTIES IMPORTED_LOCATION ${OpenCV_${module}_LIBRARY}
                        INTERFACE_INCLUDE_DIRECTORIES ${OpenCV_INCLUDE_DIRS})
endforeach()
set_target_properties(opencv_imgproc PROPERTIES INTERFACE_LINK_LIBRARIES opencv_core)
set_target_properties(opencv_imgcodecs opencv_dnn PROPERTIES INTERFACE_LINK_LIBRARIES "opencv_core;opencv_imgproc")
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(spdlog 1.10 REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

# The tests need GoogleTest (libgtest-dev, one of the tests' packages: deploy/debian-packages.txt);
# without it the product (the libraries and the programs) configures and builds, with no tests.
find_package(GTest)
set(DFGAP_TESTS ${GTest_FOUND})
if(NOT DFGAP_TESTS)
  message(NOTICE "GoogleTest (libgtest-dev) not found: the tests are left out of this build "
                 "(bash deploy/setup.sh --all installs the tests' packages)")
endif()
enable_testing()
include(GoogleTest)

# Each folder is a layer; its unit tests (foo_test.cc) sit beside the code. A test binary's cases
# carry its layer (the top folder: common, model, hal, ...) as their ctest label, and the target
# tests-<layer> builds that layer's test binaries: the arm64 build (deploy/test-arm64.sh) builds
# and runs some layers only. In a cross build the cases are listed at test time (under the
# emulator), not at build time, so the build itself never runs an arm64 binary.
# Extra compile options for the test binaries' own sources (the sanitizer builds: -O0).
set(DFGAP_TEST_COMPILE_OPTIONS "" CACHE STRING "Compile options added to each test binary's own sources")

function(dfgap_discover_tests name)
  if(DFGAP_TEST_COMPILE_OPTIONS)
    target_compile_options(${name} PRIVATE ${DFGAP_TEST_COMPILE_OPTIONS})
  endif()
  file(RELATIVE_PATH folder ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  string(REGEX REPLACE "/.*" "" layer "${folder}")
  if(NOT TARGET tests-${layer})
    add_custom_target(tests-${layer})
  endif()
  add_dependencies(tests-${layer} ${name})
  set(discovery_mode POST_BUILD)
  if(CMAKE_CROSSCOMPILING)
    set(discovery_mode PRE_TEST)
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_MODE ${discovery_mode}
                       DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "DFGAP_SOURCE_DIR=${CMAKE_SOURCE_DIR}" LABELS ${layer} ${ARGN})
endfunction()

function(dfgap_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main)
  dfgap_discover_tests(${name})
endfunction()

add_subdirectory(common)
add_subdirectory(dataset)
add_subdirectory(eval)
add_subdirectory(model)
add_subdirectory(hal)
add_subdirectory(quantize)
add_subdirectory(app)
# tests/: the tests across layers and their helpers, nothing the product needs.
if(DFGAP_TESTS)
  add_subdirectory(tests)
endif()

# The dfgap-edge Debian package (docs/deployment.md).
include(deploy/packaging.cmake)

include(deploy/no_testing_links.cmake)
dfgap_check_no_testing_links()
