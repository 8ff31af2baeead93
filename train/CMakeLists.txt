# train: the meshret command-line program (target meshret_cli, since the meshret/ library owns
# the name meshret; the program itself is build/bin/meshret).
add_executable(meshret_cli main.cpp self_check.cpp synth_command.cpp)
target_link_libraries(meshret_cli PRIVATE autograd synth)
target_include_directories(meshret_cli PRIVATE ${PROJECT_SOURCE_DIR})
set_target_properties(meshret_cli PROPERTIES OUTPUT_NAME meshret RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
