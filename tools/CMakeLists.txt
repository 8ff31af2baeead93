# Every program here reads its command line through cli/args.h (cli::Args, cli::run_tool): library args.
# Evaluation programs on the real data (not tests: they need ../shared/data and print tables).
add_executable(copy_baseline_real copy_baseline_real.cpp)
target_link_libraries(copy_baseline_real PRIVATE args train)
# What the training losses reward: Copy against the losses' own optimum on single windows.
add_executable(loss_optimum loss_optimum.cpp)
target_link_libraries(loss_optimum PRIVATE args train)
# The penetration term's sign against the penetration metric's inside test, on real clips.
add_executable(penetration_agreement penetration_agreement.cpp)
target_link_libraries(penetration_agreement PRIVATE args train)
# Copy against Copy+refine on real characters without a ground truth.
add_executable(refine_unseen refine_unseen.cpp)
target_link_libraries(refine_unseen PRIVATE args train)
# One real pair before and after the refinement, pictured (docs/refine_before_after.png).
add_executable(refine_picture refine_picture.cpp)
target_link_libraries(refine_picture PRIVATE args train)
# How the real clips' feet meet the floor: the foot contact's thresholds (meshret/feet.h).
add_executable(foot_survey foot_survey.cpp)
target_link_libraries(foot_survey PRIVATE args train)
# World joint positions of a motion as JSON (tools/blender_check.sh compares Blender's with them).
add_executable(joint_positions joint_positions.cpp)
target_link_libraries(joint_positions PRIVATE args train)
# A training checkpoint's weights alone, for models/ (README "The shipped model").
add_executable(export_model export_model.cpp)
target_link_libraries(export_model PRIVATE args train)
# How far apart two checkpoints' weights are (the data-parallel test compares N ranks with one).
add_executable(checkpoint_diff checkpoint_diff.cpp)
target_link_libraries(checkpoint_diff PRIVATE args train)
# Whether a result depends on the rest pose a target's file was saved in (issue 29): T, A20, A40.
add_executable(rest_pose_table rest_pose_table.cpp)
target_link_libraries(rest_pose_table PRIVATE args train)
