// Joint names of other rigs -> the 22 Mixamo joints: applying a name map (the format of
// read_joint_name_map, "source_name target_name" per line), and guessing one for the common
// conventions, so that `meshret inspect` can print a map the user saves and edits.
//
// Conventions the guesser knows (names compared case-insensitively, after dropping everything up
// to the last ':' or '|', and a DEF-/ORG- (Rigify) or m_avg_/f_avg_ (SMPL FBX) prefix):
//   mixamo   Hips Spine Spine1 Spine2 Neck Head LeftUpLeg ... (the 22 themselves)
//   rigify   Blender's human metarig and Rigify deform bones: spine (the hips), spine.001,
//            spine.002, spine.003, spine.004 (neck), spine.006 (head; spine.005 folds into the
//            neck), thigh.L, shin.L, foot.L, toe.L, shoulder.L, upper_arm.L, forearm.L, hand.L
//   unreal   the Unreal mannequin (UE4; UE5's extra spine_04/05 and neck_02 fold in): pelvis,
//            spine_01, spine_02, spine_03 (UE5: the highest spine_NN), neck_01, head,
//            thigh_l, calf_l, foot_l, ball_l, clavicle_l, upperarm_l, lowerarm_l, hand_l
//   smpl     pelvis, spine1..3, neck, head, left_hip, left_knee, left_ankle, left_foot,
//            left_collar, left_shoulder, left_elbow, left_wrist (also L_Hip ... as in SMPL's FBX)
#pragma once

#include <map>
#include <string>
#include <vector>

namespace geo {

using JointNameMap = std::map<std::string, std::string>;  // file joint name -> one of the 22

// The 22-joint name a file's joint stands for: map[raw], else map[prefix-stripped], else the
// prefix-stripped name itself (which matches when the rig uses Mixamo names).
std::string mapped_joint_name(const std::string& raw, const JointNameMap& map);

struct JointMapGuess {
  std::string convention;            // "mixamo", "rigify", "unreal", "smpl"; "" when none fits
  JointNameMap map;                  // file name -> 22 name, for the joints found
  std::vector<std::string> missing;  // 22 names no joint was found for
  bool complete() const { return !convention.empty() && missing.empty(); }
};

// Guesses from a rig's joint names. Picks the convention that matches the most of the 22 (ties:
// the order above); where two names stand for one joint (Rigify's DEF- and ORG- copies), the
// DEF- deform bone wins, as it carries the skin weights.
JointMapGuess guess_joint_map(const std::vector<std::string>& names);

// The map as a file for read_joint_name_map, with a header saying the convention and, as
// comments, the joints that were not found.
std::string format_joint_map(const JointMapGuess& guess, const std::string& file);

// "Spine1, LeftHand" style list of the 22 names that `names` (after mapping) does not cover.
std::vector<std::string> unmapped_joints(const std::vector<std::string>& names, const JointNameMap& map);

}  // namespace geo

namespace geo {

// A rig's joints matched to the 22: by the map, else (no map given, and Mixamo names leave
// joints unmatched) by the guessed map of a known convention.
struct JointMatch {
  std::vector<int> joint_of;  // 22: index of the rig joint standing for each of the 22
  std::vector<int> kept;      // rig joints: their index among the 22, or -1
  JointNameMap map_used;      // the given map, or the guessed one
  std::string guessed;        // the convention guessed ("" when the names or the map served)
  std::string error;          // names the file, the unmatched joints or the misplaced one
  bool ok() const { return error.empty(); }
};

// `parents[j] < j` (or -1). Each matched joint's nearest matched ancestor must be its parent in
// the 22-joint tree. `file` stands for the file in messages.
JointMatch match_mixamo_joints(const std::vector<std::string>& names, const std::vector<int>& parents,
                               const JointNameMap& map, const std::string& file);

}  // namespace geo
