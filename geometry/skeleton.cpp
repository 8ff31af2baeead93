#include "geometry/skeleton.h"

#include <cctype>
#include <cmath>

namespace geo {

const std::array<std::string, kMixamoJoints>& mixamo_joint_names() {
  static const std::array<std::string, kMixamoJoints> names = {
      "Hips",         "Spine",       "Spine1",       "Spine2",       "Neck",
      "Head",         "LeftUpLeg",   "LeftLeg",      "LeftFoot",     "LeftToeBase",
      "RightUpLeg",   "RightLeg",    "RightFoot",    "RightToeBase", "LeftShoulder",
      "LeftArm",      "LeftForeArm", "LeftHand",     "RightShoulder", "RightArm",
      "RightForeArm", "RightHand"};
  return names;
}

const std::array<int, kMixamoJoints>& mixamo_parents() {
  static const std::array<int, kMixamoJoints> parents = {-1, 0, 1, 2, 3, 4, 0, 6, 7, 8, 0,
                                                         10, 11, 12, 3, 14, 15, 16, 3, 18, 19, 20};
  return parents;
}

int Skeleton::find(const std::string& name) const {
  for (size_t j = 0; j < names.size(); ++j)
    if (names[j] == name) return static_cast<int>(j);
  return -1;
}

Skeleton make_mixamo_skeleton(const Eigen::MatrixX3d& offsets) {
  Skeleton s;
  s.names.assign(mixamo_joint_names().begin(), mixamo_joint_names().end());
  s.parents.assign(mixamo_parents().begin(), mixamo_parents().end());
  s.offsets = offsets;
  return s;
}

std::string check_skeleton(const Skeleton& s) {
  const size_t J = s.names.size();
  if (J == 0) return "skeleton has no joints";
  if (s.parents.size() != J)
    return "skeleton has " + std::to_string(J) + " names but " + std::to_string(s.parents.size()) + " parents";
  if (static_cast<size_t>(s.offsets.rows()) != J)
    return "skeleton has " + std::to_string(J) + " names but " + std::to_string(s.offsets.rows()) + " offsets";
  for (size_t j = 0; j < J; ++j) {
    const int p = s.parents[j];
    if (j == 0 && p != -1) return "joint 0 (" + s.names[0] + ") must be the root (parent -1)";
    if (j > 0 && (p < 0 || p >= static_cast<int>(j)))
      return "joint " + std::to_string(j) + " (" + s.names[j] + ") has parent " + std::to_string(p) +
             ": parents must come before their children and only joint 0 is a root";
    if (!s.offsets.row(j).allFinite())
      return "joint " + std::to_string(j) + " (" + s.names[j] + ") has a non-finite offset";
  }
  return {};
}

Eigen::MatrixX3d rest_joint_positions(const Skeleton& s) {
  const int J = s.joint_count();
  Eigen::MatrixX3d P(J, 3);
  for (int j = 0; j < J; ++j) {
    P.row(j) = s.offsets.row(j);
    if (s.parents[j] >= 0) P.row(j) += P.row(s.parents[j]);
  }
  return P;
}

std::string strip_joint_prefix(const std::string& name) {
  std::string n = name;
  const size_t cut = n.find_last_of(":|");
  if (cut != std::string::npos) n = n.substr(cut + 1);
  const std::string pre = "mixamorig";
  if (n.size() > pre.size() && n.compare(0, pre.size(), pre) == 0) {
    size_t k = pre.size();
    while (k < n.size() && std::isdigit(static_cast<unsigned char>(n[k]))) ++k;
    if (k < n.size() && n[k] == '_') n = n.substr(k + 1);
  }
  return n;
}

std::vector<std::vector<int>> joint_children(const std::vector<int>& parents) {
  std::vector<std::vector<int>> ch(parents.size());
  for (size_t j = 0; j < parents.size(); ++j)
    if (parents[j] >= 0) ch[parents[j]].push_back(static_cast<int>(j));
  return ch;
}

}  // namespace geo
