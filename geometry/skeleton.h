// Skeletons: joint names, parents in topological order, rest offsets; the 22-joint Mixamo
// skeleton of docs/DESIGN.md section 3.
//
// Legend: J joints.
//   offsets  J x 3  joint position relative to its parent in the rest pose, world-aligned axes
//                   (row 0: the root's rest position), centimetres for Mixamo data
//   parents  J      parent index, -1 for the root; parents[j] < j for every j (topological)
#pragma once

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace geo {

constexpr int kMixamoJoints = 22;

// Indices of the 22-joint skeleton, in the order of the R2ET shape files.
enum MixamoJoint : int {
  Hips = 0, Spine, Spine1, Spine2, Neck, Head,
  LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase,
  RightUpLeg, RightLeg, RightFoot, RightToeBase,
  LeftShoulder, LeftArm, LeftForeArm, LeftHand,
  RightShoulder, RightArm, RightForeArm, RightHand
};

const std::array<std::string, kMixamoJoints>& mixamo_joint_names();
const std::array<int, kMixamoJoints>& mixamo_parents();

struct Skeleton {
  std::vector<std::string> names;  // J
  std::vector<int> parents;        // J
  Eigen::MatrixX3d offsets;        // J x 3

  int joint_count() const { return static_cast<int>(names.size()); }
  // -1 when absent; exact, case-sensitive match.
  int find(const std::string& name) const;
};

// The 22-joint Mixamo skeleton with the given offsets (22 x 3).
Skeleton make_mixamo_skeleton(const Eigen::MatrixX3d& offsets);

// Empty string when the skeleton is well formed (sizes agree, parents topological, one root,
// offsets finite), else what is wrong, naming the joint.
std::string check_skeleton(const Skeleton& skeleton);

// Rest-pose world joint positions (J x 3): the running sum of offsets down the tree.
Eigen::MatrixX3d rest_joint_positions(const Skeleton& skeleton);

// "mixamorig:Hips", "mixamorig7:Hips", "mixamorig_Hips", "Armature|mixamorig:Hips" -> "Hips";
// names without a recognised prefix are returned unchanged. Everything up to the last ':' or
// '|' is dropped; a leading "mixamorig" (any digits) followed by '_' is dropped too.
std::string strip_joint_prefix(const std::string& name);

// Children of every joint (J lists).
std::vector<std::vector<int>> joint_children(const std::vector<int>& parents);

}  // namespace geo
