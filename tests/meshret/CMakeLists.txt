add_executable(test_meshret
  test_sensors.cpp
  test_posing.cpp
  test_dmi.cpp
  test_model.cpp
  test_metrics.cpp
  test_penetration.cpp
  test_refine.cpp
  test_feet.cpp
  test_rest_pose.cpp
)
target_link_libraries(test_meshret PRIVATE meshret synth gradcheck test_main)
target_compile_definitions(test_meshret PRIVATE
  MESHRET_SHARED_DATA="${MESHRET_SHARED_DATA}"
  MESHRET_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
doctest_discover_tests(test_meshret)
