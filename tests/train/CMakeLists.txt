# End-to-end runs of the meshret program and of the training pipeline.
add_test(NAME meshret_help COMMAND meshret_cli --help)
set_tests_properties(meshret_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: meshret <command>")
add_test(NAME meshret_unknown_command COMMAND meshret_cli frobnicate)
set_tests_properties(meshret_unknown_command PROPERTIES WILL_FAIL TRUE)
add_test(NAME meshret_self_check COMMAND meshret_cli self-check)
set_tests_properties(meshret_self_check PROPERTIES PASS_REGULAR_EXPRESSION "self-check passed")
add_test(NAME meshret_train_help COMMAND meshret_cli train --help)
set_tests_properties(meshret_train_help PROPERTIES PASS_REGULAR_EXPRESSION "--resume")
add_test(NAME meshret_train_bad_flag COMMAND meshret_cli train --data /nonexistent --frobnicate 1)
set_tests_properties(meshret_train_bad_flag PROPERTIES PASS_REGULAR_EXPRESSION "unknown flag --frobnicate")
add_test(NAME meshret_train_missing_data COMMAND meshret_cli train --data /nonexistent)
set_tests_properties(meshret_train_missing_data PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent: not a folder")

add_executable(test_train test_end_to_end.cpp test_retarget_real.cpp test_eval_peers.cpp test_refine_clip.cpp test_batch_retarget.cpp
                          test_pictures.cpp test_loss_plot.cpp test_split.cpp test_fbx_cli.cpp
                          test_eval_table.cpp test_shipped_model.cpp test_args.cpp)
find_package(assimp REQUIRED)
# assimp only to write the FBX test files (tests/geometry/fbx_synth.h).
target_link_libraries(test_train PRIVATE cli train test_main assimp::assimp)
target_compile_definitions(test_train PRIVATE MESHRET_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}"
                                              MESHRET_SHARED_DATA="${MESHRET_SHARED_DATA}"
                                              MESHRET_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_include_directories(test_train PRIVATE ${PROJECT_SOURCE_DIR}/tests/geometry)
doctest_discover_tests(test_train)
# synth reads its flags through the one parser (cli/args.h): a range error and an unknown flag.
add_test(NAME meshret_synth_bad_triangles COMMAND meshret_cli synth --out /tmp/never --triangles 12)
set_tests_properties(meshret_synth_bad_triangles PROPERTIES PASS_REGULAR_EXPRESSION "--triangles takes a whole number in 3000..15000, not '12'")
add_test(NAME meshret_synth_unknown_flag COMMAND meshret_cli synth --out /tmp/never --charakters 3)
set_tests_properties(meshret_synth_unknown_flag PROPERTIES PASS_REGULAR_EXPRESSION "unknown flag --charakters")
add_test(NAME meshret_retarget_bad_refine COMMAND meshret_cli retarget --method copy --refine -3)
set_tests_properties(meshret_retarget_bad_refine PROPERTIES PASS_REGULAR_EXPRESSION "--refine wants a number of steps")
add_test(NAME meshret_retarget_bad_refine_weights COMMAND meshret_cli retarget --method copy --refine-weights 1,2)
set_tests_properties(meshret_retarget_bad_refine_weights PROPERTIES PASS_REGULAR_EXPRESSION "--refine-weights wants nine weights")
# An older list of eight weights (before the feet term) is refused with the way to mend it.
add_test(NAME meshret_retarget_eight_refine_weights
         COMMAND meshret_cli retarget --method copy --refine-weights 1,40,10,1,5,100,100,20)
set_tests_properties(meshret_retarget_eight_refine_weights PROPERTIES PASS_REGULAR_EXPRESSION "the feet weight is new: add ,10")
add_test(NAME meshret_inspect_missing_file COMMAND meshret_cli inspect /nonexistent/character.npz)
set_tests_properties(meshret_inspect_missing_file PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent/character.npz")
add_test(NAME meshret_retarget_help COMMAND meshret_cli retarget --help)
set_tests_properties(meshret_retarget_help PROPERTIES PASS_REGULAR_EXPRESSION "--method model\\|copy")
add_test(NAME meshret_train_ctrl_c COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ctrl_c.sh $<TARGET_FILE:meshret_cli>
                                           ${CMAKE_CURRENT_BINARY_DIR}/ctrl_c)
set_tests_properties(meshret_train_ctrl_c PROPERTIES PASS_REGULAR_EXPRESSION "resume continued from it")
# SIGKILL at random moments (5 runs here, about 50 s; tests/train/kill_9.sh takes a count for longer runs).
add_test(NAME meshret_train_kill_9 COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_9.sh $<TARGET_FILE:meshret_cli>
                                          ${CMAKE_CURRENT_BINARY_DIR}/kill_9 5)
set_tests_properties(meshret_train_kill_9 PROPERTIES PASS_REGULAR_EXPRESSION " 0 failures")
add_test(NAME meshret_train_bad_weights COMMAND meshret_cli train --data /nonexistent --weights 1,5)
set_tests_properties(meshret_train_bad_weights PROPERTIES PASS_REGULAR_EXPRESSION "--weights wants six finite non-negative numbers")
add_test(NAME meshret_train_bad_head COMMAND meshret_cli train --data /nonexistent --head sideways)
set_tests_properties(meshret_train_bad_head PROPERTIES PASS_REGULAR_EXPRESSION "--head wants absolute or residual")
add_test(NAME meshret_train_bad_self_fraction COMMAND meshret_cli train --data /nonexistent --self-fraction 1.5)
set_tests_properties(meshret_train_bad_self_fraction PROPERTIES PASS_REGULAR_EXPRESSION "--self-fraction must be in \\[0, 1\\]")
add_test(NAME meshret_train_bad_warmup COMMAND meshret_cli train --data /nonexistent --warmup -3)
set_tests_properties(meshret_train_bad_warmup PROPERTIES PASS_REGULAR_EXPRESSION "--warmup not negative")
add_test(NAME meshret_render_help COMMAND meshret_cli render --help)
set_tests_properties(meshret_render_help PROPERTIES PASS_REGULAR_EXPRESSION "--frames a,b,c")
add_test(NAME meshret_render_missing_character COMMAND meshret_cli render --character /nonexistent/c.npz
                                                       --motion /nonexistent/m.bvh --out x.png)
set_tests_properties(meshret_render_missing_character PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent/c.npz")
add_test(NAME meshret_demo_help COMMAND meshret_cli demo --help)
set_tests_properties(meshret_demo_help PROPERTIES PASS_REGULAR_EXPRESSION "Copy\\+refine")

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
