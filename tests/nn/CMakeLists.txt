add_executable(test_nn
  test_module.cpp
  test_layers_gradcheck.cpp
  test_optim.cpp
  test_checkpoint.cpp
  test_block_pointnet.cpp
)
target_link_libraries(test_nn PRIVATE nn gradcheck test_main)
target_compile_definitions(test_nn PRIVATE MESHRET_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
doctest_discover_tests(test_nn)

# The PyTorch parity tests (fixtures committed under tests/fixtures/torch).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/parity.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/parity.cmake)
endif()
