add_executable(test_geometry
  test_rotation.cpp
  test_kinematics.cpp
  test_bvh_file.cpp
  test_mixamo_reduction.cpp
  test_reproportion.cpp
  test_npz.cpp
  test_character.cpp
  test_real_characters.cpp
  test_rays.cpp
  test_winding_number.cpp
  test_character_obj.cpp
  test_character_gltf.cpp
  test_resample.cpp
  test_loader_fuzz.cpp
  test_fuzz_findings.cpp
  test_segment_axes.cpp
  test_mirror.cpp
  test_closest_point.cpp
  test_image.cpp
  test_gltf_writer.cpp
  test_character_fbx.cpp
  test_joint_map.cpp
)
find_package(TinyGLTF REQUIRED)
find_package(assimp REQUIRED)
# tinygltf and assimp only to write glTF and FBX test assets; the loaders under test live in geometry.
target_link_libraries(test_geometry PRIVATE test_main formats TinyGLTF::TinyGLTF assimp::assimp)
target_compile_definitions(test_geometry PRIVATE
  MESHRET_SHARED_DATA="${MESHRET_SHARED_DATA}"
  MESHRET_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}"
  MESHRET_TEST_ASSETS="${CMAKE_CURRENT_SOURCE_DIR}/data")
doctest_discover_tests(test_geometry)
