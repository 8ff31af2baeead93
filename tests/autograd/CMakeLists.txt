# The finite-difference gradient checker, shared by the tests of every folder.
add_library(gradcheck STATIC gradcheck.cpp)
target_link_libraries(gradcheck PUBLIC autograd doctest::doctest)
target_include_directories(gradcheck PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(test_autograd
  test_tensor.cpp
  test_engine.cpp
  test_gradcheck_elementwise.cpp
  test_gradcheck_reduce.cpp
  test_gradcheck_linalg.cpp
  test_gradcheck_shape.cpp
  test_gradcheck_fused.cpp
  test_gradcheck_kinematics.cpp
  test_op_coverage.cpp
)
target_link_libraries(test_autograd PRIVATE autograd gradcheck test_main)
target_include_directories(test_autograd PRIVATE ${PROJECT_SOURCE_DIR})
doctest_discover_tests(test_autograd)
