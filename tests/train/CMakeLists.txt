# End-to-end runs of the training pipeline, evaluation and batch retargeting (the program's own
# flags and errors are tests/cli/).
add_executable(test_train test_end_to_end.cpp test_retarget_real.cpp test_eval_peers.cpp test_refine_clip.cpp test_batch_retarget.cpp
                          test_pictures.cpp test_loss_plot.cpp test_split.cpp
                          test_eval_table.cpp test_shipped_model.cpp)
find_package(assimp REQUIRED)
# assimp only to write the FBX test files (tests/geometry/fbx_synth.h).
target_link_libraries(test_train PRIVATE cli train test_main assimp::assimp)
target_compile_definitions(test_train PRIVATE MESHRET_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}"
                                              MESHRET_SHARED_DATA="${MESHRET_SHARED_DATA}"
                                              MESHRET_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_include_directories(test_train PRIVATE ${PROJECT_SOURCE_DIR}/tests/geometry)
doctest_discover_tests(test_train)
add_test(NAME meshret_train_ctrl_c COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ctrl_c.sh $<TARGET_FILE:meshret_cli>
                                           ${CMAKE_CURRENT_BINARY_DIR}/ctrl_c)
set_tests_properties(meshret_train_ctrl_c PROPERTIES PASS_REGULAR_EXPRESSION "resume continued from it")
# SIGKILL at random moments (5 runs here, about 50 s; tests/train/kill_9.sh takes a count for longer runs).
add_test(NAME meshret_train_kill_9 COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_9.sh $<TARGET_FILE:meshret_cli>
                                          ${CMAKE_CURRENT_BINARY_DIR}/kill_9 5)
set_tests_properties(meshret_train_kill_9 PROPERTIES PASS_REGULAR_EXPRESSION " 0 failures")

# Checks that bench/meshret_torch.py, the PyTorch twin of the network, still has the C++
# network's parameter count for every preset, and on `tiny` (two configurations) the same
# outputs and gradients from the same weights and inputs (skipped without python3-torch).
add_test(NAME bench_torch_twin_matches_network
         COMMAND ${PROJECT_SOURCE_DIR}/bench/check_torch_twin.sh $<TARGET_FILE:bench_meshret>)
set_tests_properties(bench_torch_twin_matches_network PROPERTIES SKIP_RETURN_CODE 77)

# meshret's BVH and .glb output imported into Blender, the posed joints compared with the
# project's forward kinematics (tools/blender_check.sh; skipped when blender is not installed).
add_test(NAME blender_check
         COMMAND bash ${PROJECT_SOURCE_DIR}/tools/blender_check.sh $<TARGET_FILE:meshret_cli>
                 $<TARGET_FILE:joint_positions> ${CMAKE_CURRENT_BINARY_DIR}/blender_check)
set_tests_properties(blender_check PROPERTIES SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "blender check: OK")
# The Blender add-on's operator, headless (tests/blender/addon_check.sh; skipped without blender).
add_test(NAME blender_addon
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/blender/addon_check.sh $<TARGET_FILE:meshret_cli>
                 $<TARGET_FILE:joint_positions> ${CMAKE_CURRENT_BINARY_DIR}/blender_addon)
set_tests_properties(blender_addon PROPERTIES SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "addon check: OK")

# meshret's .glb and .gltf output checked by the Khronos glTF validator (tools/validate_gltf.sh;
# skipped without node and npm's gltf-validator).
add_test(NAME gltf_validator
         COMMAND bash ${PROJECT_SOURCE_DIR}/tools/validate_gltf.sh $<TARGET_FILE:meshret_cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/gltf_validator)
set_tests_properties(gltf_validator PROPERTIES SKIP_RETURN_CODE 77 PASS_REGULAR_EXPRESSION "glTF validation: OK")
# A missing client skips its check, except where MESHRET_REQUIRE_CLIENTS=1 (CI) makes it fail
# (tools/client_check.sh); here with a Blender that does not exist.
add_test(NAME client_missing_skips
         COMMAND env MESHRET_BLENDER=/nonexistent/blender MESHRET_REQUIRE_CLIENTS=0 bash ${PROJECT_SOURCE_DIR}/tools/blender_check.sh
                 $<TARGET_FILE:meshret_cli> $<TARGET_FILE:joint_positions> ${CMAKE_CURRENT_BINARY_DIR}/client_missing_skips)
set_tests_properties(client_missing_skips PROPERTIES PASS_REGULAR_EXPRESSION "^skipped: /nonexistent/blender is not installed")
add_test(NAME client_missing_fails_when_required
         COMMAND bash -c "out=$(\"$@\"); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && [[ $out == failed:* ]]" _
                 env MESHRET_BLENDER=/nonexistent/blender MESHRET_REQUIRE_CLIENTS=1 bash ${PROJECT_SOURCE_DIR}/tools/blender_check.sh
                 $<TARGET_FILE:meshret_cli> $<TARGET_FILE:joint_positions> ${CMAKE_CURRENT_BINARY_DIR}/client_missing_fails)

# Data-parallel training over MPI against one process (only in a build with MPI: train/).
if(MESHRET_WITH_MPI AND MPIEXEC_EXECUTABLE)
  add_test(NAME mpi_data_parallel_matches_one_process
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_parity.sh $<TARGET_FILE:meshret_cli> $<TARGET_FILE:checkpoint_diff>
                   ${CMAKE_CURRENT_BINARY_DIR}/mpi_parity)
endif()

# examples/first_loss on two characters and a clip of a small synthetic dataset written here.
add_test(NAME example_first_loss
         COMMAND bash -c "set -e; d=$1; rm -rf $d; $0 synth --out $d --characters 2 --clips 2 --triangles 3000 --no-ground-truth >/dev/null; a=$(ls $d/characters/*.npz | head -1); b=$(ls $d/characters/*.npz | tail -1); $2 $a $b $(ls $d/motions/$(basename $a .npz)/*.bvh | head -1)"
                 $<TARGET_FILE:meshret_cli> ${CMAKE_CURRENT_BINARY_DIR}/example_first_loss $<TARGET_FILE:first_loss>)
set_tests_properties(example_first_loss PROPERTIES PASS_REGULAR_EXPRESSION "DMI pairs: loss [0-9.]+ .*\\|gradient\\| [0-9]")
