# libFuzzer targets, one per loader (configured only with -DMESHRET_FUZZ=ON and clang; the normal
# build never sees this folder). Each target links libFuzzer's main; the libraries it calls are
# instrumented by the top-level MESHRET_FUZZ flags. Seeds: corpus/<target>/, made by fuzz_seeds.
find_package(nlohmann_json REQUIRED)
find_package(TinyGLTF REQUIRED)

set(MESHRET_FUZZ_TARGETS fuzz_bvh fuzz_npz fuzz_obj fuzz_gltf fuzz_fbx fuzz_checkpoint fuzz_split)

add_executable(fuzz_bvh fuzz_bvh.cpp)
target_link_libraries(fuzz_bvh PRIVATE formats)
add_executable(fuzz_npz fuzz_npz.cpp)
target_link_libraries(fuzz_npz PRIVATE formats)
add_executable(fuzz_obj fuzz_obj.cpp)
target_link_libraries(fuzz_obj PRIVATE formats)
add_executable(fuzz_gltf fuzz_gltf.cpp)
target_link_libraries(fuzz_gltf PRIVATE formats)
add_executable(fuzz_fbx fuzz_fbx.cpp)
target_link_libraries(fuzz_fbx PRIVATE formats)
add_executable(fuzz_checkpoint fuzz_checkpoint.cpp)
target_link_libraries(fuzz_checkpoint PRIVATE nn)
# The split reader alone, not the train library (which would pull the whole model in).
add_executable(fuzz_split fuzz_split.cpp ${CMAKE_SOURCE_DIR}/train/split.cpp)
target_include_directories(fuzz_split PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(fuzz_split PRIVATE nlohmann_json::nlohmann_json)
foreach(t ${MESHRET_FUZZ_TARGETS})
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()

# Writes the seed corpora into corpus/ from the synthetic generator (run once; output committed).
add_executable(fuzz_seeds make_seeds.cpp ${CMAKE_SOURCE_DIR}/train/split.cpp)
target_include_directories(fuzz_seeds PRIVATE ${CMAKE_SOURCE_DIR}/tests/geometry)
# The test headers want these paths; the seed generator uses neither.
target_compile_definitions(fuzz_seeds PRIVATE MESHRET_TEST_TMP="/tmp" MESHRET_SHARED_DATA="")
# DOCTEST_CONFIG_DISABLE empties the REQUIREs of write_model, leaving its parameters unused.
target_compile_options(fuzz_seeds PRIVATE -Wno-unused-parameter)
find_package(assimp REQUIRED)
target_link_libraries(fuzz_seeds PRIVATE synth nn TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json assimp::assimp)

add_custom_target(fuzz_targets DEPENDS ${MESHRET_FUZZ_TARGETS} fuzz_seeds)

# A smoke run in ctest: each target over its seeds and a few thousand mutations (seconds). The long
# runs are tools/fuzz_table's, by hand.
foreach(t ${MESHRET_FUZZ_TARGETS})
  string(REPLACE "fuzz_" "" name ${t})
  # New inputs go to the first folder, a scratch one, so the committed seeds stay as they are.
  set(scratch ${CMAKE_CURRENT_BINARY_DIR}/smoke/${name})
  # FBX runs at a few executions a second on its 100-150 KB seeds (assimp parses all of each).
  set(runs 3000)
  if(name STREQUAL "fbx")
    set(runs 100)
  endif()
  add_test(NAME fuzz_smoke_${name}
           COMMAND sh -c "rm -rf '${scratch}' && mkdir -p '${scratch}' && exec '$<TARGET_FILE:${t}>' -runs=${runs} -seed=1 \
                          -rss_limit_mb=2048 -artifact_prefix='${scratch}/' '${scratch}' '${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}'")
  set_tests_properties(fuzz_smoke_${name} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1" TIMEOUT 120)
endforeach()
