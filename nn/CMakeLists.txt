# nn: layers, optimisers and checkpoints on the project's autograd. Depends on autograd only.
add_library(nn STATIC
  module.cpp
  activation.cpp
  linear.cpp
  mlp.cpp
  block_pointnet.cpp
  attention.cpp
  transformer.cpp
  conv1d.cpp
  optim.cpp
  checkpoint.cpp
)
target_include_directories(nn PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nn PUBLIC autograd files)
