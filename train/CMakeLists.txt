# train: the data pipeline, the training loop, evaluation and batch retargeting (library `train`).
# The meshret command-line program is in cli/, which depends on train.
find_package(nlohmann_json REQUIRED)
add_library(train STATIC
  progress.cpp
  split.cpp
  dataset.cpp
  trainer.cpp
  distributed.cpp
  batch_retarget.cpp
  distill.cpp
  evaluation.cpp
  peer_outputs.cpp
  pictures.cpp
  loss_plot.cpp
  frame_picture.cpp
)
target_include_directories(train PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(train PUBLIC meshret synth nlohmann_json::nlohmann_json)
# Data-parallel training over MPI (train/distributed.h, issue 30): on when an MPI is found
# (Debian: libopenmpi-dev), unless -DMESHRET_MPI=OFF; ON makes a missing MPI an error. The
# default build and tools/setup need none.
set(MESHRET_MPI AUTO CACHE STRING "data-parallel training over MPI: AUTO (when found), ON or OFF")
set(MESHRET_WITH_MPI OFF PARENT_SCOPE)
if(NOT MESHRET_MPI STREQUAL "OFF")
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    target_link_libraries(train PUBLIC MPI::MPI_CXX)
    target_compile_definitions(train PRIVATE MESHRET_WITH_MPI)
    set(MESHRET_WITH_MPI ON PARENT_SCOPE)
    message(STATUS "meshret: data-parallel training over MPI (${MPI_CXX_LIBRARIES})")
  elseif(MESHRET_MPI STREQUAL "ON")
    message(FATAL_ERROR "MESHRET_MPI=ON but no MPI was found (Debian: apt-get install libopenmpi-dev openmpi-bin)")
  endif()
endif()
# Where the shipped model is looked for (models/meshret_small.ckpt of this source tree).
target_compile_definitions(train PRIVATE MESHRET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
