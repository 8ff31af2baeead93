# train: the data pipeline, the training loop, evaluation and batch retargeting (library `train`), and
# the meshret command-line program (target meshret_cli, since the meshret/ library owns the name
# meshret; the program itself is build/bin/meshret).
find_package(nlohmann_json REQUIRED)
add_library(train STATIC
  args.cpp
  progress.cpp
  split.cpp
  dataset.cpp
  trainer.cpp
  batch_retarget.cpp
  distill.cpp
  evaluation.cpp
  peer_outputs.cpp
  commands.cpp
  character_flags.cpp
  pictures.cpp
  loss_plot.cpp
  render_command.cpp
  frame_picture.cpp
  self_check.cpp
  synth_command.cpp
)
target_include_directories(train PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(train PUBLIC meshret synth nlohmann_json::nlohmann_json)
# Where the shipped model is looked for (models/meshret_small.ckpt of this source tree).
target_compile_definitions(train PRIVATE MESHRET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(meshret_cli main.cpp)
target_link_libraries(meshret_cli PRIVATE train)
set_target_properties(meshret_cli PROPERTIES OUTPUT_NAME meshret RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
