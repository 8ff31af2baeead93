# geometry/: rotations, skeletons, kinematics, skinning, file formats, rays, inside tests.
# Depends on Eigen only, plus zlib (npz deflate), tinyobjloader (OBJ), tinygltf (glTF) and
# assimp (FBX; Debian's libassimp-dev, found through its CMake package).
add_library(geometry STATIC
  rotation.cpp
  skeleton.cpp
  forward_kinematics.cpp
  skinning.cpp
  bvh_file.cpp
  mixamo_clip.cpp
  mixamo_reduction.cpp
  reproportion.cpp
  npz.cpp
  character.cpp
  character_npz.cpp
  ray_triangle.cpp
  box_tree.cpp
  aabb_tree.cpp
  normals.cpp
  surface_frame.cpp
  winding_number.cpp
  character_convention.cpp
  bone_weights.cpp
  weights_file.cpp
  image.cpp
  character_obj.cpp
  gltf_scene.cpp
  character_gltf.cpp
  motion_gltf.cpp
  gltf_writer.cpp
  resample.cpp
  segment_axes.cpp
  mirror.cpp
  closest_point.cpp
  joint_map.cpp
  rest_pose.cpp
  assimp_scene.cpp
  character_fbx.cpp
  motion_fbx.cpp
  file_formats.cpp
)
target_include_directories(geometry PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(geometry PUBLIC Eigen3::Eigen files)
find_package(ZLIB REQUIRED)
target_link_libraries(geometry PRIVATE ZLIB::ZLIB)
# The watertight ray-triangle test relies on an edge function computed for one triangle being
# the exact negative of the same edge's function in its neighbour; fused multiply-adds
# (-march=native enables FMA contraction) break that symmetry and let rays leak through edges.
set_source_files_properties(ray_triangle.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
find_package(tinyobjloader REQUIRED)
find_package(TinyGLTF REQUIRED)
target_link_libraries(geometry PRIVATE tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF)
# assimp reads FBX (character_fbx, motion_fbx); only geometry's .cpp files include it.
find_package(assimp REQUIRED)
target_link_libraries(geometry PRIVATE assimp::assimp)
# Empty unless the top-level compiler check turned GCC's SLP vectorizer off (CMakeLists.txt).
target_compile_options(geometry PRIVATE ${MESHRET_SLP_SAFE_FLAGS})
