# train: the meshret command-line program.
add_executable(meshret main.cpp self_check.cpp)
target_link_libraries(meshret PRIVATE autograd)
target_include_directories(meshret PRIVATE ${PROJECT_SOURCE_DIR})
# The program sits at the top of the build folder: build/meshret.
set_target_properties(meshret PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
