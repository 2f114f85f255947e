# CMake toolchain file of the arm64 cross build: Debian's GCC 12 cross compilers
# (g++-aarch64-linux-gnu) against the arm64 sysroot of deploy/arm64-sysroot.sh, whose libraries
# and CMake / pkg-config files are the only ones found. Test binaries run under qemu-aarch64
# (qemu-user) with the sysroot as their root for the loader and libraries. Usage:
#
#   cmake -S . -B build-arm64 -G Ninja --toolchain deploy/aarch64-linux-gnu.cmake \
#     -DDFGAP_SYSROOT="$(deploy/arm64-sysroot.sh | tail -1)"
#
# (deploy/test-arm64.sh does that.) DFGAP_SYSROOT may also come from the environment.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

if(NOT DFGAP_SYSROOT AND DEFINED ENV{DFGAP_SYSROOT})
  set(DFGAP_SYSROOT "$ENV{DFGAP_SYSROOT}")
endif()
if(NOT DFGAP_SYSROOT OR NOT EXISTS "${DFGAP_SYSROOT}/usr/include/aarch64-linux-gnu")
  message(FATAL_ERROR "DFGAP_SYSROOT='${DFGAP_SYSROOT}' is not an arm64 sysroot: "
                      "pass -DDFGAP_SYSROOT=\"$(deploy/arm64-sysroot.sh | tail -1)\"")
endif()
# try_compile projects read this file again: hand them the sysroot.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES DFGAP_SYSROOT)

set(CMAKE_SYSROOT "${DFGAP_SYSROOT}")
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc-12)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++-12)

# Libraries, headers and packages from the sysroot only; programs (protoc-like tools, python)
# from the build machine.
set(CMAKE_FIND_ROOT_PATH "${DFGAP_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config (libzip, libmodbus, libgpiodcxx, libcamera, libturbojpeg): the sysroot's .pc files,
# their paths prefixed with it.
set(ENV{PKG_CONFIG_LIBDIR}
    "${DFGAP_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${DFGAP_SYSROOT}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${DFGAP_SYSROOT}")

# ctest (and gtest_discover_tests) run the arm64 binaries under qemu-aarch64; -L makes the
# sysroot the root for the dynamic loader and its library search.
find_program(DFGAP_QEMU_AARCH64 qemu-aarch64 REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR "${DFGAP_QEMU_AARCH64};-L;${DFGAP_SYSROOT}")

# The dfgap-edge package (deploy/packaging.cmake) is an arm64 one, its Depends computed by
# dpkg-shlibdeps from the sysroot's libraries and dpkg database (deploy/cross-shlibdeps/).
set(DFGAP_DEB_ARCHITECTURE arm64)
set(CPACK_DFGAP_SYSROOT "${DFGAP_SYSROOT}")
set(CPACK_PROJECT_CONFIG_FILE "${CMAKE_CURRENT_LIST_DIR}/cross-shlibdeps/cpack-shlibdeps.cmake")
