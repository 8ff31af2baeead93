#include "formats/joint_map.h"

#include "formats/mixamo_reduction.h"
#include "geometry/skeleton.h"

#include "mixamo_synth.h"
#include "test_util.h"

#include <fstream>

using namespace geo;

namespace {

// The names of the 22 in a convention, in the order of the 22, plus a few extra joints of it.
std::vector<std::string> rigify_names(const std::string& prefix) {
  std::vector<std::string> n = {"spine", "spine.001", "spine.002", "spine.003", "spine.004", "spine.006"};
  for (const char* side : {"L", "R"})
    for (const char* b : {"thigh", "shin", "foot", "toe"}) n.push_back(std::string(b) + "." + side);
  for (const char* side : {"L", "R"})
    for (const char* b : {"shoulder", "upper_arm", "forearm", "hand"}) n.push_back(std::string(b) + "." + side);
  for (auto& s : n) s = prefix + s;
  n.push_back(prefix + "spine.005");
  n.push_back(prefix + "f_index.01.L");
  n.push_back(prefix + "upper_arm.L.001");  // a twist bone
  return n;
}

std::vector<std::string> unreal_names(bool ue5) {
  std::vector<std::string> n = {"pelvis", "spine_01", "spine_02", ue5 ? "spine_05" : "spine_03", "neck_01", "head"};
  for (const char* side : {"l", "r"})
    for (const char* b : {"thigh", "calf", "foot", "ball"}) n.push_back(std::string(b) + "_" + side);
  for (const char* side : {"l", "r"})
    for (const char* b : {"clavicle", "upperarm", "lowerarm", "hand"}) n.push_back(std::string(b) + "_" + side);
  n.push_back("root");
  if (ue5) n.insert(n.end(), {"spine_03", "spine_04", "neck_02"});
  n.push_back("index_01_l");
  return n;
}

std::vector<std::string> smpl_names(bool fbx_style) {
  if (fbx_style) {  // SMPL's own FBX: m_avg_ prefix, L_/R_ sides
    std::vector<std::string> n = {"m_avg_Pelvis", "m_avg_Spine1", "m_avg_Spine2", "m_avg_Spine3", "m_avg_Neck", "m_avg_Head"};
    for (const char* side : {"L", "R"})
      for (const char* b : {"Hip", "Knee", "Ankle", "Foot"}) n.push_back(std::string("m_avg_") + side + "_" + b);
    for (const char* side : {"L", "R"})
      for (const char* b : {"Collar", "Shoulder", "Elbow", "Wrist"}) n.push_back(std::string("m_avg_") + side + "_" + b);
    n.push_back("m_avg_L_Hand");
    return n;
  }
  std::vector<std::string> n = {"pelvis", "spine1", "spine2", "spine3", "neck", "head"};
  for (const char* side : {"left", "right"})
    for (const char* b : {"hip", "knee", "ankle", "foot"}) n.push_back(std::string(side) + "_" + b);
  for (const char* side : {"left", "right"})
    for (const char* b : {"collar", "shoulder", "elbow", "wrist"}) n.push_back(std::string(side) + "_" + b);
  return n;
}

// The 22 names of the convention lists above are in the order Hips..Head, Left leg, Right leg,
// Left arm, Right arm; the 22's own order has the right leg before the arms, the same.
void check_guess(const std::vector<std::string>& names, const std::string& convention) {
  const JointMapGuess g = guess_joint_map(names);
  CHECK(g.convention == convention);
  CHECK_MESSAGE(g.missing.empty(), g.missing.size() << " missing, first " << (g.missing.empty() ? "" : g.missing[0]));
  for (int k = 0; k < kMixamoJoints; ++k) {
    auto it = g.map.find(names[size_t(k)]);
    REQUIRE_MESSAGE(it != g.map.end(), names[size_t(k)] << " not mapped");
    CHECK(it->second == mixamo_joint_names()[size_t(k)]);
  }
  CHECK(g.map.size() == 22);  // no extra joint (fingers, twist bones, roots) is mapped
}

}  // namespace

TEST_CASE("joint-map guesser: Mixamo, Rigify (metarig and DEF- bones), Unreal (UE4, UE5), SMPL (two spellings)") {
  std::vector<std::string> mixamo;
  for (const auto& n : mixamo_joint_names()) mixamo.push_back("mixamorig:" + n);
  check_guess(mixamo, "mixamo");
  check_guess(rigify_names(""), "rigify");
  check_guess(rigify_names("DEF-"), "rigify");
  check_guess(unreal_names(false), "unreal");
  check_guess(unreal_names(true), "unreal");
  check_guess(smpl_names(false), "smpl");
  check_guess(smpl_names(true), "smpl");

  // Rigify keeps ORG- copies beside the DEF- bones: the skinned DEF- ones win.
  std::vector<std::string> both = rigify_names("DEF-"), org = rigify_names("ORG-");
  both.insert(both.begin(), org.begin(), org.end());
  const JointMapGuess g = guess_joint_map(both);
  CHECK(g.complete());
  for (const auto& [name, joint] : g.map) CHECK(name.rfind("DEF-", 0) == 0);

  // Unknown names: no convention, all 22 missing; a partial rig lists what it lacks.
  CHECK(guess_joint_map({"bone1", "bone2"}).convention.empty());
  CHECK(guess_joint_map({"bone1", "bone2"}).missing.size() == 22);
  std::vector<std::string> partial = unreal_names(false);
  partial.erase(std::find(partial.begin(), partial.end(), "lowerarm_l"));
  const JointMapGuess p = guess_joint_map(partial);
  CHECK(p.convention == "unreal");
  REQUIRE(p.missing.size() == 1);
  CHECK(p.missing[0] == "LeftForeArm");
  const std::string text = format_joint_map(p, "rig.fbx");
  CHECK(text.find("lowerarm_r RightForeArm\n") != std::string::npos);
  CHECK(text.find("# missing: LeftForeArm") != std::string::npos);
}

TEST_CASE("joint-map files: a printed guess reads back, and a BVH with Rigify names is reduced through the guess") {
  const JointMapGuess g = guess_joint_map(smpl_names(true));
  const std::string path = geo_test::tmp_path("smpl.map");
  std::ofstream(path) << format_joint_map(g, "smpl.fbx");
  JointNameMap m;
  REQUIRE(read_joint_name_map(path, m).empty());
  CHECK(m == g.map);
  // Names with spaces (3ds Max Biped): the last word is the Mixamo joint.
  std::ofstream(path) << "Bip01 L UpperArm   LeftArm  # a comment\n  Bip01 Pelvis\tHips\n";
  JointNameMap biped;
  REQUIRE(read_joint_name_map(path, biped).empty());
  CHECK(biped.at("Bip01 L UpperArm") == "LeftArm");
  CHECK(biped.at("Bip01 Pelvis") == "Hips");
  std::ofstream(path) << "Bip01 Pelvis\n";
  const std::string e = read_joint_name_map(path, biped);
  CHECK(e.find("smpl.map:1: 'Pelvis' is not one of the 22 Mixamo joints") != std::string::npos);

  // The synthetic 65-joint Mixamo BVH renamed to Rigify's DEF- names (fingers keep theirs).
  geo_test::SynthOptions so;
  so.prefix = "";
  BvhFile b = geo_test::synth_mixamo_bvh(so);
  const std::vector<std::string> rig = rigify_names("DEF-");
  // rigify_names follows the order Hips..Head, left leg, right leg, left arm, right arm = the 22's.
  for (BvhJoint& j : b.joints)
    for (int k = 0; k < kMixamoJoints; ++k)
      if (j.name == mixamo_joint_names()[size_t(k)]) j.name = rig[size_t(k)];
  const MixamoReductionResult plain = reduce_to_mixamo(geo_test::synth_mixamo_bvh(so), "mixamo.bvh");
  const MixamoReductionResult guessed = reduce_to_mixamo(b, "rigify.bvh");
  REQUIRE_MESSAGE(guessed.ok(), guessed.error);
  REQUIRE(plain.ok());
  bool said = false;
  for (const auto& w : guessed.warnings) said |= w.find("taken as rigify names") != std::string::npos;
  CHECK(said);
  CHECK((guessed.clip.Q - plain.clip.Q).cwiseAbs().maxCoeff() < 1e-12);

  // A map naming a joint the file does not have: the error lists the 22 joint left unmapped.
  MixamoReductionOptions bad;
  bad.name_map = g.map;  // SMPL names: none of them is in this BVH
  bad.name_map["DEF-spine"] = "Hips";
  const MixamoReductionResult r = reduce_to_mixamo(b, "rigify.bvh", bad);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error.find("rigify.bvh: joint(s) of the 22-joint Mixamo skeleton not found: Spine, Spine1") != std::string::npos);
  CHECK(r.error.find("not in the joint map either") != std::string::npos);
}
