#include "geometry/rest_pose.h"

#include "geometry/forward_kinematics.h"
#include "geometry/rotation.h"

#include <Eigen/Geometry>

#include <cmath>

namespace geo {

RestPoseChange t_pose_change(const Skeleton& skeleton, double tolerance_deg) {
  RestPoseChange c;
  c.file_skeleton = skeleton;
  std::vector<Eigen::Matrix3d> D(kMixamoJoints, Eigen::Matrix3d::Identity());
  Eigen::MatrixX3d P = rest_joint_positions(skeleton);
  bool any = false;
  for (int side = 0; side < 2; ++side) {
    const Eigen::Vector3d target = side == 0 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d(-Eigen::Vector3d::UnitX());
    const int arm = side == 0 ? LeftArm : RightArm, fore = side == 0 ? LeftForeArm : RightForeArm,
              hand = side == 0 ? LeftHand : RightHand;
    // Straighten the upper arm, then the forearm as the upper arm's turn left it.
    Eigen::Matrix3d acc = Eigen::Matrix3d::Identity();
    for (const auto& [j, child] : {std::pair{arm, fore}, std::pair{fore, hand}}) {
      const Eigen::Vector3d d = acc * (P.row(child) - P.row(j)).transpose();
      if (d.norm() < 1e-9) continue;
      const Eigen::Matrix3d turn = Eigen::Quaterniond::FromTwoVectors(d.normalized(), target).toRotationMatrix();
      const double angle = Eigen::AngleAxisd(turn).angle() * 180 / M_PI;
      if (angle > tolerance_deg) any = true;
      c.max_angle_deg = std::max(c.max_angle_deg, angle);
      acc = turn * acc;
      D[size_t(j)] = acc;
    }
    D[size_t(hand)] = acc;
  }
  if (any) c.world = D;
  return c;
}

Eigen::MatrixX4d change_pose(const RestPoseChange& change) {
  Eigen::MatrixX4d Q(kMixamoJoints, 4);
  for (int j = 0; j < kMixamoJoints; ++j) {
    const int p = mixamo_parents()[size_t(j)];
    const Eigen::Matrix3d Dp = p >= 0 ? change.world[size_t(p)] : Eigen::Matrix3d::Identity();
    // BVH-style local rotation of the pose whose world rotations are D: Dp^T Dj.
    Q.row(j) = quat_to_row(matrix_to_quat(Dp.transpose() * change.world[size_t(j)])).transpose();
  }
  return Q;
}

namespace {

// local' = A_parent local B_j^T per frame, with A, B the world rotations given.
MixamoClip conjugate(const MixamoClip& clip, const std::vector<Eigen::Matrix3d>& A, const std::vector<Eigen::Matrix3d>& B) {
  MixamoClip out = clip;
  for (int t = 0; t < clip.frame_count(); ++t)
    for (int j = 0; j < kMixamoJoints; ++j) {
      const int p = mixamo_parents()[size_t(j)];
      const Eigen::Matrix3d Ap = p >= 0 ? A[size_t(p)] : Eigen::Matrix3d::Identity();
      const int64_t r = int64_t(t) * kMixamoJoints + j;
      const Eigen::Matrix3d local = quat_to_matrix(quat_from_row(clip.Q.row(r).transpose()));
      out.Q.row(r) = quat_to_row(matrix_to_quat(Ap * local * B[size_t(j)].transpose())).transpose();
    }
  return out;
}

}  // namespace

Skeleton t_pose_skeleton(const RestPoseChange& change) {
  if (!change.active()) return change.file_skeleton;
  Matrix3dList R;
  Eigen::MatrixX3d P;
  forward_kinematics(change.file_skeleton, change_pose(change), change.file_skeleton.offsets.row(0), R, P);
  Eigen::MatrixX3d offsets(kMixamoJoints, 3);
  for (int k = 0; k < kMixamoJoints; ++k) {
    const int p = mixamo_parents()[size_t(k)];
    offsets.row(k) = P.row(k) - (p >= 0 ? Eigen::RowVector3d(P.row(p)) : Eigen::RowVector3d::Zero());
  }
  return make_mixamo_skeleton(offsets);
}

MixamoClip clip_to_t_pose(const MixamoClip& clip, const RestPoseChange& change) {
  if (!change.active()) return clip;
  MixamoClip out = conjugate(clip, change.world, change.world);
  out.skeleton = t_pose_skeleton(change);
  return out;
}

MixamoClip clip_to_file_rest(const MixamoClip& clip, const RestPoseChange& change) {
  if (!change.active()) return clip;
  std::vector<Eigen::Matrix3d> inv(change.world.size());
  for (size_t j = 0; j < inv.size(); ++j) inv[j] = change.world[j].transpose();
  MixamoClip out = conjugate(clip, inv, inv);
  out.skeleton = change.file_skeleton;
  return out;
}

}  // namespace geo
