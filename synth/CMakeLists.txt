# synth/: the embedded synthetic data (issue 5): seeded characters, contact-rich motions and
# their contact-preserving ground truth on every other character. Depends on geometry/ and formats/ only.
add_library(synth STATIC
  contour_grid.cpp
  mesh_checks.cpp
  character_generator.cpp
  surface_anchor.cpp
  two_bone_ik.cpp
  motion_generator.cpp
  dataset.cpp
)
target_include_directories(synth PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(synth PUBLIC geometry formats)
