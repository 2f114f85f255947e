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
