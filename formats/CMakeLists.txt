# formats/: reading and writing files: characters (npz, OBJ + weights, glTF, FBX and other assimp
# formats), motions (BVH, glTF, FBX), outputs (BVH, glTF), the 22-joint reduction and joint maps,
# pictures (PNG). Namespace geo, like geometry/, whose types the readers return. Depends on
# geometry, plus zlib (npz deflate, PNG), tinyobjloader (OBJ), tinygltf (glTF) and assimp (FBX;
# Debian's libassimp-dev, found through its CMake package).
add_library(formats STATIC
  bvh_file.cpp
  mixamo_reduction.cpp
  npz.cpp
  character_npz.cpp
  character_convention.cpp
  weights_file.cpp
  image.cpp
  character_obj.cpp
  joint_map.cpp
  gltf_scene.cpp
  character_gltf.cpp
  motion_gltf.cpp
  gltf_writer.cpp
  assimp_scene.cpp
  character_fbx.cpp
  motion_fbx.cpp
  file_formats.cpp
)
target_include_directories(formats PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(formats PUBLIC geometry files)
find_package(ZLIB REQUIRED)
target_link_libraries(formats PRIVATE ZLIB::ZLIB)
find_package(tinyobjloader REQUIRED)
find_package(TinyGLTF REQUIRED)
target_link_libraries(formats PRIVATE tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF)
# assimp reads FBX (character_fbx, motion_fbx); only formats' .cpp files include it.
find_package(assimp REQUIRED)
target_link_libraries(formats PRIVATE assimp::assimp)
# Empty unless the top-level compiler check turned GCC's SLP vectorizer off (CMakeLists.txt).
target_compile_options(formats PRIVATE ${MESHRET_SLP_SAFE_FLAGS})
