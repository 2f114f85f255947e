pkg_check_modules(LIBGPIODCXX REQUIRED IMPORTED_TARGET libgpiodcxx>=1.6)

# gpio_lines.cc is the only user of libgpiod's C++ binding.
add_library(dfgap_gpio gpio_lines.cc plc_gpio.cc)
target_link_libraries(dfgap_gpio PUBLIC dfgap_plc PRIVATE PkgConfig::LIBGPIODCXX)

if(DFGAP_TESTS)
  dfgap_test(gpio_test plc_gpio_test.cc)
  target_link_libraries(gpio_test PRIVATE dfgap_gpio)
endif()
