# The Debian package `dfgap-edge` (CPack DEB): the service binary, the shipped int8 model, the
# example configuration as a conffile, the systemd unit and our maintainer scripts
# (docs/deployment.md). `ninja -C build deb` (or `cpack -G DEB` in the build folder) writes
# build/dfgap-edge_<version>_<arch>.deb. Paths the other parts of the project rely on:
#   /usr/bin/dfgap-edge, /usr/share/dfgap-edge/dfgap-edge-int8.dfgap,
#   /etc/dfgap-edge/dfgap-edge.toml, /lib/systemd/system/dfgap-edge.service, user dfgap-edge,
#   /lib/udev/rules.d/60-dfgap-edge-gpio.rules (gpiochips to the gpio group).

# `install` copies what the package holds; it must not build every tool and test first.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY TRUE)

set(DFGAP_PACKAGE_PREFIX /usr)
set(DFGAP_PACKAGE_MODEL ${DFGAP_PACKAGE_PREFIX}/share/dfgap-edge/dfgap-edge-int8.dfgap)
set(DFGAP_PACKAGE_CONFIG /etc/dfgap-edge/dfgap-edge.toml)

# The architecture is the target's, not necessarily this machine's: a cross toolchain file sets
# DFGAP_DEB_ARCHITECTURE (arm64); natively it is dpkg's.
if(NOT DEFINED DFGAP_DEB_ARCHITECTURE)
  execute_process(COMMAND dpkg --print-architecture OUTPUT_VARIABLE _dfgap_dpkg_arch
                  OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _dfgap_dpkg_rc)
  if(NOT _dfgap_dpkg_rc EQUAL 0)
    message(FATAL_ERROR "dpkg --print-architecture failed; set DFGAP_DEB_ARCHITECTURE")
  endif()
  set(DFGAP_DEB_ARCHITECTURE ${_dfgap_dpkg_arch} CACHE STRING "Debian architecture of the dfgap-edge package")
endif()
option(DFGAP_DEB_SHLIBDEPS "Compute the package's Depends with dpkg-shlibdeps" ON)

# The installed configuration: the example (every field at its default) with the installed model.
file(READ ${CMAKE_SOURCE_DIR}/app/edge/example.toml _dfgap_example)
string(FIND "${_dfgap_example}" "path = \"model/weights/dfgap-edge-int8.dfgap\"" _dfgap_model_line)
if(_dfgap_model_line LESS 0)
  message(FATAL_ERROR "app/edge/example.toml: no model.path line to point at ${DFGAP_PACKAGE_MODEL}")
endif()
string(REPLACE "path = \"model/weights/dfgap-edge-int8.dfgap\"" "path = \"${DFGAP_PACKAGE_MODEL}\""
       _dfgap_installed "${_dfgap_example}")
string(REPLACE "# dfgap-edge configuration:"
       "# dfgap-edge configuration as installed by the dfgap-edge package (a conffile: your changes survive\n# upgrades; `systemctl restart dfgap-edge` applies them). The example:"
       _dfgap_installed "${_dfgap_installed}")
file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/deploy/dfgap-edge.toml CONTENT "${_dfgap_installed}" @ONLY)

install(TARGETS dfgap-edge RUNTIME DESTINATION bin COMPONENT service)
install(FILES ${CMAKE_SOURCE_DIR}/model/weights/dfgap-edge-int8.dfgap DESTINATION share/dfgap-edge COMPONENT service)
install(FILES ${CMAKE_BINARY_DIR}/deploy/dfgap-edge.toml DESTINATION /etc/dfgap-edge COMPONENT service)
install(FILES ${CMAKE_SOURCE_DIR}/systemd/dfgap-edge.service DESTINATION /lib/systemd/system COMPONENT service)
install(FILES ${CMAKE_SOURCE_DIR}/deploy/debian/60-dfgap-edge-gpio.rules DESTINATION /lib/udev/rules.d COMPONENT service)
# Debian's policy: a native package's changelog, compressed (gzip -9n: no name, no time).
execute_process(COMMAND gzip -9nc ${CMAKE_SOURCE_DIR}/deploy/debian/changelog
                OUTPUT_FILE ${CMAKE_BINARY_DIR}/deploy/changelog.gz COMMAND_ERROR_IS_FATAL ANY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/deploy/debian/changelog)
# The manual page, compressed as Debian's policy asks (gzip -9n).
execute_process(COMMAND gzip -9nc ${CMAKE_SOURCE_DIR}/deploy/debian/dfgap-edge.1
                OUTPUT_FILE ${CMAKE_BINARY_DIR}/deploy/dfgap-edge.1.gz COMMAND_ERROR_IS_FATAL ANY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/deploy/debian/dfgap-edge.1)
install(FILES ${CMAKE_BINARY_DIR}/deploy/dfgap-edge.1.gz DESTINATION share/man/man1 COMPONENT service)
install(FILES ${CMAKE_SOURCE_DIR}/docs/deployment.md ${CMAKE_SOURCE_DIR}/deploy/debian/copyright
              ${CMAKE_BINARY_DIR}/deploy/changelog.gz
        DESTINATION share/doc/dfgap-edge COMPONENT service)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME dfgap-edge)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX ${DFGAP_PACKAGE_PREFIX})
set(CPACK_PACKAGE_CONTACT "DFGAP Edge maintainers <maintainers@users.noreply.dfgapedge.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "edge camera perception of GAParts and their poses for a PLC")
# CPack starts each description line with the space Debian's control format asks for.
set(CPACK_PACKAGE_DESCRIPTION "A boot-time systemd service: frames from a V4L2 or libcamera camera go\n\
through DFGAP (GAPart segmentation and a 6D pose per part, an int8 network);\n\
the part poses and grasp targets are served to a PLC over Modbus TCP / RTU\n\
and GPIO lines.")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${DFGAP_DEB_ARCHITECTURE})
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ${DFGAP_DEB_SHLIBDEPS})
# adduser and deb-systemd-helper run in the maintainer scripts; the rest comes from dpkg-shlibdeps.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, init-system-helpers (>= 1.54)")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_SOURCE_DIR}/deploy/debian/conffiles ${CMAKE_SOURCE_DIR}/deploy/debian/postinst
    ${CMAKE_SOURCE_DIR}/deploy/debian/prerm ${CMAKE_SOURCE_DIR}/deploy/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
set(CPACK_STRIP_FILES TRUE)
set(CPACK_PACKAGE_DIRECTORY ${CMAKE_BINARY_DIR})
include(CPack)

add_custom_target(deb COMMAND ${CMAKE_CPACK_COMMAND} -G DEB --config ${CMAKE_BINARY_DIR}/CPackConfig.cmake
                  DEPENDS dfgap-edge WORKING_DIRECTORY ${CMAKE_BINARY_DIR} USES_TERMINAL
                  COMMENT "dfgap-edge_${PROJECT_VERSION}_${DFGAP_DEB_ARCHITECTURE}.deb")
