add_executable(test_synth
  test_character_generator.cpp
  test_motion_generator.cpp
  test_dataset.cpp
)
target_link_libraries(test_synth PRIVATE synth test_main)
target_compile_definitions(test_synth PRIVATE MESHRET_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
doctest_discover_tests(test_synth)
