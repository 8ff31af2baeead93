add_executable(test_files
  test_input_file.cpp
  test_atomic_file.cpp
  test_extension.cpp
  test_child_process.cpp
)
target_link_libraries(test_files PRIVATE files test_main)
target_compile_definitions(test_files PRIVATE MESHRET_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
doctest_discover_tests(test_files)
