# PyTorch parity tests (tests/nn/test_torch_parity.cpp) against the fixtures committed under
# tests/fixtures/torch; regenerate them with `/usr/bin/python3 tools/make_torch_fixtures.py`.
# Included from tests/nn/CMakeLists.txt. No PyTorch is needed to build or run them.
add_executable(test_nn_parity ${CMAKE_CURRENT_LIST_DIR}/test_torch_parity.cpp)
target_link_libraries(test_nn_parity PRIVATE nn test_main)
target_compile_definitions(test_nn_parity PRIVATE MESHRET_FIXTURES="${PROJECT_SOURCE_DIR}/tests/fixtures")
doctest_discover_tests(test_nn_parity)
