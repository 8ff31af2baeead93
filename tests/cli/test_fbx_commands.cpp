// `meshret inspect` and `meshret retarget` on the user's own files: FBX characters and motions,
// a rig with Unreal mannequin names in an A-pose, in metres, Z up (issue 16).
#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli/commands.h"
#include "formats/bvh_file.h"
#include "formats/character_gltf.h"
#include "formats/gltf_writer.h"
#include "formats/joint_map.h"
#include "formats/mixamo_reduction.h"
#include "meshret/evaluate.h"
#include "tests/geometry/a_pose.h"
#include "tests/geometry/fbx_synth.h"
#include "tests/geometry/random_clip.h"
#include "tests/geometry/synth_character.h"
#include "tests/train/run_command.h"

using namespace geo;
using meshret_test::run;

namespace {

const std::map<std::string, std::string> kUnreal = {
    {"Hips", "pelvis"},          {"Spine", "spine_01"},          {"Spine1", "spine_02"},     {"Spine2", "spine_03"},
    {"Neck", "neck_01"},         {"Head", "head"},               {"LeftUpLeg", "thigh_l"},   {"LeftLeg", "calf_l"},
    {"LeftFoot", "foot_l"},      {"LeftToeBase", "ball_l"},      {"RightUpLeg", "thigh_r"},  {"RightLeg", "calf_r"},
    {"RightFoot", "foot_r"},     {"RightToeBase", "ball_r"},     {"LeftShoulder", "clavicle_l"},
    {"LeftArm", "upperarm_l"},   {"LeftForeArm", "lowerarm_l"},  {"LeftHand", "hand_l"},
    {"RightShoulder", "clavicle_r"}, {"RightArm", "upperarm_r"}, {"RightForeArm", "lowerarm_r"},
    {"RightHand", "hand_r"}};

}  // namespace

TEST_CASE("inspect and retarget an A-posed FBX rig with Unreal names, in metres and Z up") {
  Character t = geo_test::synth_character();
  REQUIRE(finalize_character(t).empty());
  std::string error;
  const Character a = geo_test::a_posed(t, 40, &error);
  REQUIRE_MESSAGE(error.empty(), error);
  geo_test::FbxSynthOptions rig;
  rig.prefix = "";
  rig.rename = kUnreal;
  rig.unit_scale_factor = 100;
  rig.axes = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  rig.up_axis = 2, rig.front_axis = 1, rig.front_sign = -1;
  const std::string target = geo_test::write_synth_fbx(a, rig, "user_rig.fbx");
  REQUIRE(!target.empty());

  // The source: the T-posed character with a Mixamo-named take.
  const MixamoClip clip = geo_test::random_clip(t.skeleton, 4, 4, 0.3, Eigen::RowVector3d::Zero());
  geo_test::FbxSynthOptions src;
  src.clip = &clip;
  const std::string source = geo_test::write_synth_fbx(t, src, "source_take.fbx");

  std::string out;
  const std::string map_file = geo_test::tmp_path("user_rig.map");
  REQUIRE(run(meshret::cli::run_inspect_command, {"inspect", target, "--joint-map-out", map_file}, out) == 0);
  CHECK(out.find("joint map (unreal names) written to") != std::string::npos);
  CHECK(out.find("character, 22 joints") != std::string::npos);
  CHECK(out.find("not a T-pose") != std::string::npos);
  CHECK(out.find("100 cm per unit (the file's UnitScaleFactor)") != std::string::npos);
  JointNameMap map;
  REQUIRE(read_joint_name_map(map_file, map).empty());
  CHECK(map.at("lowerarm_l") == "LeftForeArm");
  REQUIRE(run(meshret::cli::run_inspect_command, {"inspect", target}, out) == 0);
  CHECK(out.find("    upperarm_r RightArm") != std::string::npos);  // the printed map

  // A map that misses a joint: the error lists it.
  const std::string bad_map = geo_test::tmp_path("bad.map");
  std::ofstream(bad_map) << "pelvis Hips\n";
  CHECK(run(meshret::cli::run_inspect_command, {"inspect", target, "--joint-map", bad_map}, out) == 1);

  const std::string result = geo_test::tmp_path("take_on_user_rig.bvh");
  REQUIRE(run(meshret::cli::run_retarget_command,
              {"retarget", "--method", "copy", "--refine", "0", "--source", source, "--target", target, "--motion",
               source, "--joint-map", map_file, "--out", result},
              out) == 0);
  const BvhReadResult r = read_bvh(result);
  REQUIRE_MESSAGE(r.ok(), r.error);
  CHECK(r.bvh.frame_count() == 4);
  CHECK(r.bvh.joints[0].name == "pelvis");  // the rig's own names
  // Written on the rig's own (A-pose) rest: the upper arm's OFFSET child points 40 degrees down.
  const MixamoReductionResult red = reduce_to_mixamo(r.bvh, result, {map});
  REQUIRE_MESSAGE(red.ok(), red.error);
  const Eigen::Vector3d fore = red.clip.skeleton.offsets.row(LeftForeArm).transpose();
  CHECK(std::asin(fore.normalized().y()) * 180 / M_PI == doctest::Approx(-40).epsilon(0.01));

  // The same as a .glb: the rig's own A-posed rest mesh and names, playing the same motion.
  const std::string glb = geo_test::tmp_path("take_on_user_rig.glb");
  REQUIRE(run(meshret::cli::run_retarget_command,
              {"retarget", "--method", "copy", "--refine", "0", "--source", source, "--target", target, "--motion",
               source, "--joint-map", map_file, "--out", glb},
              out) == 0);
  GltfCharacterOptions as_is;
  as_is.joint_map = map;
  as_is.convention.t_pose = false;  // read the rest pose the file holds
  const CharacterLoadResult written = load_character_gltf(glb, as_is);
  REQUIRE_MESSAGE(written.ok(), written.error);
  CHECK(written.character.file_joint_names[LeftForeArm] == "lowerarm_l");
  const Eigen::Vector3d glb_fore = written.character.skeleton.offsets.row(LeftForeArm).transpose();
  CHECK(std::asin(glb_fore.normalized().y()) * 180 / M_PI == doctest::Approx(-40).epsilon(0.01));
  // The A-posed mesh, not the T-posed one: its arm span is the A-pose's.
  const auto span = [](const Character& c) { return c.V.col(0).maxCoeff() - c.V.col(0).minCoeff(); };
  MESSAGE("arm span: written " << span(written.character) << ", A-pose " << span(a) << ", T-pose " << span(t));
  CHECK(span(written.character) == doctest::Approx(span(a)).epsilon(0.01));
  CHECK(span(written.character) < 0.9 * span(t));
  // Its animation: the BVH's motion, joint for joint in the world.
  const MixamoClip from_glb = meshret::load_clip(glb, nullptr, map), from_bvh = meshret::load_clip(result, nullptr, map);
  REQUIRE(from_glb.frame_count() == from_bvh.frame_count());
  CHECK((geo_test::joints_of(from_glb) - geo_test::joints_of(from_bvh)).cwiseAbs().maxCoeff() < 0.05);
}

TEST_CASE("inspect a glTF file: its animation, or that it has none; metres without a warning") {
  Character t = geo_test::synth_character();
  REQUIRE(finalize_character(t).empty());
  const MixamoClip clip = geo_test::random_clip(t.skeleton, 4, 4, 0.3, t.rest_joints.row(0));
  const std::string animated = geo_test::tmp_path("inspect_animated.glb"), still = geo_test::tmp_path("inspect_still.glb");
  REQUIRE(write_gltf(animated, t, &clip).empty());
  REQUIRE(write_gltf(still, t, nullptr).empty());
  std::string out;
  REQUIRE(run(meshret::cli::run_inspect_command, {"inspect", animated}, out) == 0);
  CHECK_MESSAGE(out.find(animated + ": motion, 4 frames at 0.0333") != std::string::npos, out);
  CHECK(out.find("character, 22 joints") != std::string::npos);
  CHECK(out.find("units m (from the height") != std::string::npos);
  CHECK_MESSAGE(out.find("warning") == std::string::npos, out);  // glTF is in metres: nothing to warn about
  REQUIRE(run(meshret::cli::run_inspect_command, {"inspect", still}, out) == 0);
  CHECK(out.find(still + ": no animation in it") != std::string::npos);
  CHECK(out.find("character, 22 joints") != std::string::npos);

  // Plain Copy takes microseconds: the rate is not printed as a meaningless huge number.
  const std::string result = geo_test::tmp_path("inspect_copy.bvh");
  REQUIRE(run(meshret::cli::run_retarget_command,
              {"retarget", "--method", "copy", "--refine", "0", "--source", animated, "--target", still, "--motion",
               animated, "--out", result},
              out) == 0);
  CHECK_MESSAGE(out.find("e+") == std::string::npos, out);
  CHECK(out.find("wrote " + result + ": 4 frames") != std::string::npos);
}
