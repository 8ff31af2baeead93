# geometry/: rotations, skeletons, kinematics, skinning, file formats, rays, inside tests.
# Depends on Eigen only, plus zlib (npz deflate), tinyobjloader (OBJ) and tinygltf (glTF).
add_library(geometry STATIC
  rotation.cpp
  skeleton.cpp
  forward_kinematics.cpp
  skinning.cpp
  bvh_file.cpp
  mixamo_reduction.cpp
  npz.cpp
  character.cpp
  character_npz.cpp
)
target_include_directories(geometry PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(geometry PUBLIC Eigen3::Eigen)
find_package(ZLIB REQUIRED)
target_link_libraries(geometry PRIVATE ZLIB::ZLIB)
