dfgap_test(fixture_test fixture_test.cc)
target_link_libraries(fixture_test PRIVATE dfgap_synth)

# The Python dataset reader (dataset/python/dfgap_dataset), tested with Debian's interpreter
# (numpy + OpenCV, no torch). The fixture part reads the committed split made by the C++
# generator and skips while it does not exist.
add_test(NAME python_dataset_reader
         COMMAND /usr/bin/python3 -m unittest -v test_views
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/dataset/python)
set_tests_properties(python_dataset_reader PROPERTIES
  ENVIRONMENT "DFGAP_FIXTURE_DIR=${CMAKE_SOURCE_DIR}/tests/fixtures/tiny/train;DFGAP_EVAL=$<TARGET_FILE:dfgap-eval>;PYTHONDONTWRITEBYTECODE=1")

dfgap_test(eval_fixture_test eval_fixture_test.cc)
target_link_libraries(eval_fixture_test PRIVATE dfgap_eval)

dfgap_test(corrupt_view_test corrupt_view_test.cc)
target_link_libraries(corrupt_view_test PRIVATE dfgap_dataset)

# The reference model (model/train), tested with Debian's torch through pytest.
add_test(NAME python_reference_model
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider tests
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/model/train)
set_tests_properties(python_reference_model PROPERTIES ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")

# The PLC interface against real Modbus peers (docs/modbus.md): mbpoll and Debian's pymodbus
# drive dfgap-plc-demo over TCP on 127.0.0.1 (tests/plc/).
add_test(NAME plc_modbus_tcp
         COMMAND /usr/bin/python3 -m unittest -v test_modbus_tcp
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/plc)
set_tests_properties(plc_modbus_tcp PROPERTIES TIMEOUT 300
  ENVIRONMENT "DFGAP_PLC_DEMO=$<TARGET_FILE:dfgap-plc-demo>;PYTHONDONTWRITEBYTECODE=1")

# ... and over RTU on a socat pseudo-terminal pair (mbpoll -m rtu, pymodbus's serial client).
add_test(NAME plc_modbus_rtu
         COMMAND /usr/bin/python3 -m unittest -v test_modbus_rtu
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/plc)
set_tests_properties(plc_modbus_rtu PROPERTIES TIMEOUT 300
  ENVIRONMENT "DFGAP_PLC_DEMO=$<TARGET_FILE:dfgap-plc-demo>;PYTHONDONTWRITEBYTECODE=1")

# GPIO against the kernel's gpio-sim driver in an emulated machine (tests/hil/hil.sh): a trigger
# edge from the sim side gives a result-valid edge the sim side reads. Skips (exit 77, reason
# printed) only where the machine cannot boot the x86-64 guest; the kernel, the out-of-tree
# modules and the base initramfs are cached under ~/.cache/dfgap/hil. The emulated-machine tests
# take turns (RESOURCE_LOCK): each guest has two CPUs, and their timing checks want them.
add_test(NAME hil_gpio_sim
         COMMAND ${CMAKE_SOURCE_DIR}/tests/hil/hil.sh gpio_sim $<TARGET_FILE:dfgap-plc-demo> mbpoll)
set_tests_properties(hil_gpio_sim PROPERTIES TIMEOUT 1200 SKIP_RETURN_CODE 77 RESOURCE_LOCK dfgap_hil)

# docs/modbus.md's worked example, run against dfgap-plc-demo: the document prints what mbpoll prints.
add_test(NAME plc_docs_example
         COMMAND /usr/bin/python3 -m unittest -v test_docs_example
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/plc)
set_tests_properties(plc_docs_example PROPERTIES TIMEOUT 120
  ENVIRONMENT "DFGAP_PLC_DEMO=$<TARGET_FILE:dfgap-plc-demo>;DFGAP_SOURCE_DIR=${CMAKE_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")

# The camera HAL against real drivers in the emulated machine: vivid (V4L2, shipped by Debian) in
# YUYV and NV12 at 640x480 30 fps with a slow consumer and an unplug, and vimc (libcamera 0.0.3,
# built out of tree) with the IPA files of Debian's libcamera-ipa. dfgap-camera-check does the
# checks in the guest (tests/hil/camera_check.cc).
add_executable(dfgap-camera-check hil/camera_check.cc)
target_link_libraries(dfgap-camera-check PRIVATE dfgap_camera CLI11::CLI11)
add_test(NAME hil_camera_v4l2
         COMMAND ${CMAKE_SOURCE_DIR}/tests/hil/hil.sh camera_v4l2 $<TARGET_FILE:dfgap-camera-check>
                 $<TARGET_FILE:dfgap-camera>)
set_tests_properties(hil_camera_v4l2 PROPERTIES TIMEOUT 1200 SKIP_RETURN_CODE 77 RESOURCE_LOCK dfgap_hil)
pkg_get_variable(LIBCAMERA_LIBDIR libcamera libdir)
add_test(NAME hil_camera_libcamera
         COMMAND ${CMAKE_SOURCE_DIR}/tests/hil/hil.sh camera_libcamera
                 --copy ${LIBCAMERA_LIBDIR}/libcamera/ipa_vimc.so --copy ${LIBCAMERA_LIBDIR}/libcamera/ipa_vimc.so.sign
                 --copy ${LIBCAMERA_LIBDIR}/libcamera/vimc_ipa_proxy --copy /usr/share/libcamera/ipa/vimc/vimc.conf
                 $<TARGET_FILE:dfgap-camera-check>)
set_tests_properties(hil_camera_libcamera PROPERTIES TIMEOUT 1200 SKIP_RETURN_CODE 77 RESOURCE_LOCK dfgap_hil)

# dfgap-edge run on the real dependencies in the emulated machine: vivid streaming into the shipped
# int8 model, gpio-sim lines, mbpoll as the PLC. app_gpio_trigger: one frame per accepted trigger
# edge and none without, the BUSY / READY / RESULT_VALID lines. app_camera_lost: vivid unbound
# while streaming for longer than twice the watchdog time, under dfgap-notify-watchdog (systemd's
# notify socket and WatchdogSec= in the guest; tests/hil/notify_watchdog.cc): the same process
# keeps serving Modbus and feeding the watchdog and shows the fault (ERROR_CODE 1, the error line,
# not ONLINE, not READY), then bound again (reopened in the same process, a trigger gives a frame);
# then a start with the camera missing (READY, Modbus served, error 1) and the camera bound later.
# app_gpio_lost: the trigger's gpio-sim chip removed under the same watchdog stand-in: logged once,
# ERROR_CODE 6 over Modbus, the keep-alives stop and the watchdog ends the service.
add_executable(dfgap-notify-watchdog hil/notify_watchdog.cc)
foreach(edge_hil_test app_gpio_trigger app_camera_lost app_gpio_lost)
  add_test(NAME hil_${edge_hil_test}
           COMMAND ${CMAKE_SOURCE_DIR}/tests/hil/hil.sh ${edge_hil_test}
                   --data ${CMAKE_SOURCE_DIR}/model/weights/dfgap-edge-int8.dfgap $<TARGET_FILE:dfgap-edge> mbpoll
                   $<TARGET_FILE:dfgap-notify-watchdog>)
  set_tests_properties(hil_${edge_hil_test} PROPERTIES TIMEOUT 1200 SKIP_RETURN_CODE 77 RESOURCE_LOCK dfgap_hil)
endforeach()

# The boot-time service (docs/deployment.md, tests/service/): dfgap-edge run against a real notify
# socket (READY after the model and the first frame, keep-alives while frames flow and none while
# the process is stopped); the unit through systemd-analyze verify and security (exposure <= 3.0);
# the .deb from cpack checked with dpkg-deb and lintian and its unpacked binary run.
add_test(NAME service_notify COMMAND /usr/bin/python3 -m unittest -v test_notify
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/service)
set_tests_properties(service_notify PROPERTIES TIMEOUT 300
  ENVIRONMENT "DFGAP_EDGE=$<TARGET_FILE:dfgap-edge>;DFGAP_SOURCE_DIR=${CMAKE_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
add_test(NAME service_unit COMMAND /usr/bin/python3 -m unittest -v test_unit
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/service)
set_tests_properties(service_unit PROPERTIES TIMEOUT 120
  ENVIRONMENT "DFGAP_EDGE=$<TARGET_FILE:dfgap-edge>;DFGAP_SOURCE_DIR=${CMAKE_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
add_test(NAME service_package COMMAND /usr/bin/python3 -m unittest -v test_package
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/service)
set_tests_properties(service_package PROPERTIES TIMEOUT 600
  ENVIRONMENT "DFGAP_BUILD_DIR=${CMAKE_BINARY_DIR};DFGAP_SOURCE_DIR=${CMAKE_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")

# The boot test (tests/boot/boot_test.sh, docs/deployment.md#the-boot-test): an emulated x86-64
# machine boots Debian bookworm with systemd, the dfgap-edge package built here is installed
# with dpkg at that boot, the service must reach READY on vivid, answer a host Modbus client
# through a port forward, and come back after a SIGSTOP through its watchdog. boot_package makes
# the .deb (CPack, into build/boot) for it. The root image is built once (a few minutes) and
# cached under ~/.cache/dfgap/boot; it takes turns with the other emulated-machine tests.
if(NOT CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "x86_64")
  add_test(NAME boot_package
           COMMAND ${CMAKE_CPACK_COMMAND} -G DEB --config ${CMAKE_BINARY_DIR}/CPackConfig.cmake
                   -B ${CMAKE_BINARY_DIR}/boot
           WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  # The longest test (minutes, mostly waiting on the emulated machine): a high COST makes ctest
  # start it first on a clean clone (no cost data yet), so the rest of the suite runs beside it.
  set_tests_properties(boot_package PROPERTIES TIMEOUT 600 FIXTURES_SETUP dfgap_deb LABELS boot COST 10000)
  add_test(NAME boot_service
           COMMAND ${CMAKE_SOURCE_DIR}/tests/boot/boot_test.sh
                   ${CMAKE_BINARY_DIR}/boot/dfgap-edge_${PROJECT_VERSION}_amd64.deb)
  set_tests_properties(boot_service PROPERTIES TIMEOUT 2400 SKIP_RETURN_CODE 77 RESOURCE_LOCK dfgap_hil
                       FIXTURES_REQUIRED dfgap_deb LABELS boot COST 10000)
endif()

# deploy/no_testing_links.cmake, which the configure runs over the real targets, on a fixture
# project: a product executable reaching a *_testing library must stop the configure with a
# message naming both; without that link it configures.
foreach(variant bad good)
  set(_link OFF)
  if(variant STREQUAL "bad")
    set(_link ON)
  endif()
  add_test(NAME cmake_no_testing_links_${variant}
           COMMAND ${CMAKE_COMMAND} -S ${CMAKE_SOURCE_DIR}/deploy/no_testing_links_test
                   -B ${CMAKE_BINARY_DIR}/no_testing_links/${variant} -DLINK_TESTING=${_link})
  set_tests_properties(cmake_no_testing_links_${variant} PROPERTIES LABELS deploy TIMEOUT 120)
endforeach()
set_tests_properties(cmake_no_testing_links_bad PROPERTIES PASS_REGULAR_EXPRESSION
                     "dfgap-fixture is a product target but links the test support library[ \n]+fixture_testing")
