pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET libcamera>=0.0.3)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)

# The sources, the recording format and the conversion; libcamera only in libcamera_source.cc.
add_library(dfgap_camera pixel_format.cc frame.cc frame_source.cc recording_format.cc recorder.cc
            replay_source.cc rgb_conversion.cc v4l2_source.cc libcamera_source.cc open_source.cc latest_buffer.cc
            reopening_source.cc)
# Its own unit: included in a batch, GCC takes its Impl's anonymous-namespace members for a header's
# (-Wsubobject-linkage).
set_source_files_properties(libcamera_source.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_link_libraries(dfgap_camera PUBLIC dfgap_common opencv_core opencv_imgproc opencv_imgcodecs
                      PUBLIC Threads::Threads PRIVATE PkgConfig::LIBCAMERA PkgConfig::TURBOJPEG)

if(DFGAP_TESTS)
  dfgap_test(camera_test frame_test.cc recording_format_test.cc recorder_test.cc replay_source_test.cc
             rgb_conversion_test.cc latest_buffer_test.cc reopening_source_test.cc)
  target_link_libraries(camera_test PRIVATE dfgap_camera)

  # Its own binary: it interposes malloc for the whole process.
  dfgap_test(camera_no_allocation_test no_allocation_test.cc)
  target_link_libraries(camera_no_allocation_test PRIVATE dfgap_camera)
endif()

# The recording reader under libFuzzer, ASan and UBSan (DFGAP_FUZZ; deploy/fuzz.sh): the replay
# source, the format and the RGB conversion compiled into the target for coverage.
if(DFGAP_FUZZ)
  add_executable(dfgap_recording_fuzz recording_fuzz.cc recording_format.cc replay_source.cc rgb_conversion.cc
                 pixel_format.cc frame.cc frame_source.cc)
  target_compile_options(dfgap_recording_fuzz PRIVATE ${DFGAP_FUZZ_FLAGS})
  target_link_options(dfgap_recording_fuzz PRIVATE ${DFGAP_FUZZ_FLAGS})
  target_link_libraries(dfgap_recording_fuzz PRIVATE dfgap_common opencv_core opencv_imgproc opencv_imgcodecs
                        PkgConfig::TURBOJPEG)
endif()
