# cli: the meshret command-line program: one file per command (library `cli`), and the program
# (target meshret_cli, since the meshret/ library owns the name meshret; the program itself is
# build/bin/meshret), whose main.cpp holds the table of the commands. Depends on train.
#
# The argument parser is a library of its own, `args`, on autograd's error type alone, so that
# tools/ and bench/ programs parse as the commands do without linking the whole program.
add_library(args STATIC args.cpp)
target_include_directories(args PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(args PUBLIC autograd)

add_library(cli STATIC
  character_flags.cpp
  command_common.cpp
  train_command.cpp
  retarget_command.cpp
  inspect_command.cpp
  eval_command.cpp
  demo_command.cpp
  render_command.cpp
  self_check.cpp
  synth_command.cpp
)
target_include_directories(cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cli PUBLIC args train)

add_executable(meshret_cli main.cpp)
target_link_libraries(meshret_cli PRIVATE cli)
set_target_properties(meshret_cli PROPERTIES OUTPUT_NAME meshret RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
