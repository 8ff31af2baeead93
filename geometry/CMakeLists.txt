# geometry/: rotations, skeletons, kinematics, skinning, the character, rays, inside tests,
# nearest points. Depends on Eigen and files/ only; the file formats are formats/, one floor up.
add_library(geometry STATIC
  rotation.cpp
  skeleton.cpp
  forward_kinematics.cpp
  skinning.cpp
  mixamo_clip.cpp
  reproportion.cpp
  character.cpp
  ray_triangle.cpp
  box_tree.cpp
  aabb_tree.cpp
  normals.cpp
  surface_frame.cpp
  winding_number.cpp
  bone_weights.cpp
  resample.cpp
  segment_axes.cpp
  mirror.cpp
  closest_point.cpp
  rest_pose.cpp
)
target_include_directories(geometry PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(geometry PUBLIC Eigen3::Eigen files)
# The watertight ray-triangle test relies on an edge function computed for one triangle being
# the exact negative of the same edge's function in its neighbour; fused multiply-adds
# (-march=native enables FMA contraction) break that symmetry and let rays leak through edges.
set_source_files_properties(ray_triangle.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# Empty unless the top-level compiler check turned GCC's SLP vectorizer off (CMakeLists.txt).
target_compile_options(geometry PRIVATE ${MESHRET_SLP_SAFE_FLAGS})
