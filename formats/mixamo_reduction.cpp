#include "formats/mixamo_reduction.h"

#include <algorithm>
#include <fstream>

#include "geometry/forward_kinematics.h"
#include "files/input_file.h"
#include "formats/joint_map.h"
#include "geometry/rotation.h"

namespace geo {

MixamoReductionResult reduce_to_mixamo(const BvhFile& bvh, const std::string& name,
                                       const MixamoReductionOptions& options) {
  MixamoReductionResult res;
  const auto& names22 = mixamo_joint_names();
  const auto& parents22 = mixamo_parents();
  const int J = bvh.joint_count();
  std::vector<std::string> names;
  for (const BvhJoint& j : bvh.joints) names.push_back(j.name);
  const JointMatch match = match_mixamo_joints(names, bvh.parents(), options.name_map, name);
  if (!match.ok()) {
    res.error = match.error;
    return res;
  }
  if (!match.guessed.empty())
    res.warnings.push_back(name + ": joint names taken as " + match.guessed +
                           " names (a guessed joint map; `meshret inspect` prints it)");
  const std::vector<int>& kept = match.kept;  // BVH joint -> 22 index
  const std::vector<int>& src = match.joint_of;
  const int dropped = J - kMixamoJoints;
  if (dropped > 0) {
    // Dropped joints that lie between kept ones (not leaves like fingers) are worth telling.
    std::vector<char> between(J, 0);
    for (int k = 0; k < kMixamoJoints; ++k)
      for (int a = bvh.joints[src[k]].parent; a >= 0 && kept[a] < 0; a = bvh.joints[a].parent) between[a] = 1;
    std::string list;
    for (int j = 0; j < J; ++j)
      if (between[j]) list += (list.empty() ? "" : ", ") + bvh.joints[j].name;
    if (!list.empty())
      res.warnings.push_back(name + ": joints between kept ones folded into their kept child: " + list);
  }

  // Rest pose: all channels zero, so every frame is world-aligned and positions are offset sums.
  Eigen::MatrixX3d Prest(J, 3);
  for (int j = 0; j < J; ++j) {
    Prest.row(j) = bvh.joints[j].offset.transpose();
    if (bvh.joints[j].parent >= 0) Prest.row(j) += Prest.row(bvh.joints[j].parent);
  }
  Eigen::MatrixX3d off(kMixamoJoints, 3);
  for (int k = 0; k < kMixamoJoints; ++k) {
    off.row(k) = Prest.row(src[k]);
    if (parents22[k] >= 0) off.row(k) -= Prest.row(src[parents22[k]]);
  }
  MixamoClip& clip = res.clip;
  clip.skeleton = make_mixamo_skeleton(off);
  clip.frame_time = bvh.frame_time;

  Matrix3dList R;
  Eigen::MatrixX3d P;
  bvh_forward_kinematics(bvh, R, P);
  const int T = bvh.frame_count();
  clip.Q.resize(static_cast<Eigen::Index>(T) * kMixamoJoints, 4);
  clip.root.resize(T, 3);
  for (int t = 0; t < T; ++t) {
    const size_t b = static_cast<size_t>(t) * J;
    for (int k = 0; k < kMixamoJoints; ++k) {
      const Eigen::Matrix3d& Rk = R[b + src[k]];
      const Eigen::Matrix3d Rl = parents22[k] < 0 ? Rk : Eigen::Matrix3d(R[b + src[parents22[k]]].transpose() * Rk);
      clip.Q.row(static_cast<Eigen::Index>(t) * kMixamoJoints + k) = quat_to_row(matrix_to_quat(Rl)).transpose();
    }
    clip.root.row(t) = P.row(static_cast<Eigen::Index>(b) + src[0]);
  }
  res.source_joint = src;

  // Measure: world positions of the kept joints before and after.
  Matrix3dList R2;
  Eigen::MatrixX3d P2;
  forward_kinematics(clip.skeleton, clip.Q, clip.root, R2, P2);
  double worst = 0.0;
  int worst_t = 0, worst_k = 0;
  for (int t = 0; t < T; ++t)
    for (int k = 0; k < kMixamoJoints; ++k) {
      const double e =
          (P2.row(static_cast<Eigen::Index>(t) * kMixamoJoints + k) - P.row(static_cast<Eigen::Index>(t) * J + src[k]))
              .norm();
      if (e > worst) {
        worst = e;
        worst_t = t;
        worst_k = k;
      }
    }
  res.max_position_error = worst;
  if (worst > options.position_tolerance)
    res.warnings.push_back(name + ": reduction moves joint " + names22[worst_k] + " by " + std::to_string(worst) +
                           " at frame " + std::to_string(worst_t) +
                           " (dropped joints between kept ones have OFFSETs and rotate or translate)");
  return res;
}

std::string read_joint_name_map(const std::string& path, std::map<std::string, std::string>& map) {
  std::ifstream in = files::open_input_file(path);
  if (!in) return files::cannot_open_message(path);
  std::string line;
  int ln = 0;
  const auto& names22 = mixamo_joint_names();
  while (std::getline(in, line)) {
    ++ln;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    // The last word is the Mixamo joint; everything before it is the file's joint name, which
    // may hold spaces (3ds Max Biped's "Bip01 L UpperArm").
    const size_t end = line.find_last_not_of(" \t");
    if (end == std::string::npos) continue;
    const size_t split = line.find_last_of(" \t", end);
    const size_t first = line.find_first_not_of(" \t");
    if (split == std::string::npos || split < first)
      return path + ":" + std::to_string(ln) + ": expected 'source_name target_name'";
    const std::string b = line.substr(split + 1, end - split);
    const std::string a = line.substr(first, line.find_last_not_of(" \t", split) - first + 1);
    bool known = false;
    for (const auto& n : names22) known |= (n == b);
    if (!known) return path + ":" + std::to_string(ln) + ": '" + b + "' is not one of the 22 Mixamo joints";
    map[a] = b;
  }
  return {};
}

}  // namespace geo
