# CPack's project configuration in the arm64 build (deploy/aarch64-linux-gnu.cmake names it):
# dpkg-shlibdeps computes the .deb's Depends from the arm64 sysroot's libraries and their dpkg
# information instead of this machine's. cpack reads this file at packaging time, so
# `ninja -C build-arm64 deb` and `cpack -G DEB` both get it; dpkg-shlibdeps inherits the
# environment set here.
#   DEB_HOST_ARCH   the package's architecture: arm64 symbols, aarch64-linux-gnu-objdump
#   PATH            deploy/cross-shlibdeps/dpkg-query first (the sysroot's dpkg database)
#   -l dirs         the sysroot's library folders, searched before this machine's
if(NOT CPACK_DFGAP_SYSROOT OR NOT EXISTS "${CPACK_DFGAP_SYSROOT}/var/lib/dpkg/status")
  message(FATAL_ERROR "cpack-shlibdeps: '${CPACK_DFGAP_SYSROOT}' has no dpkg database (deploy/arm64-sysroot.sh)")
endif()
set(ENV{DEB_HOST_ARCH} "${CPACK_DEBIAN_PACKAGE_ARCHITECTURE}")
set(ENV{DFGAP_SYSROOT} "${CPACK_DFGAP_SYSROOT}")
set(ENV{PATH} "${CMAKE_CURRENT_LIST_DIR}:$ENV{PATH}")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS
    "${CPACK_DFGAP_SYSROOT}/lib/aarch64-linux-gnu;${CPACK_DFGAP_SYSROOT}/usr/lib/aarch64-linux-gnu")
