// Analytic two-bone inverse kinematics (shoulder - elbow - wrist), with the elbow as a hinge.
//
// The chain starts at `root` with bone lengths a (upper) and b (lower). In the rest pose both
// bones point along rest_dir (a straight limb, as in the T-pose) and the hinge axis is
// rest_hinge (orthogonal to rest_dir; a positive rotation about it bends the lower bone).
// The solution puts the end at `target` when |target - root| lies in [|a - b|, a + b] (else at
// the closest reachable point on the line towards it), the elbow towards `pole`.
//
//   elbow angle from the law of cosines: cos(alpha) = (a^2 + d^2 - b^2) / (2 a d) at the root;
//   elbow = root + a (cos(alpha) u + sin(alpha) v), u = (target - root) / d, v = pole made
//   orthogonal to u; the hinge axis becomes normalize(v x u), so the lower bone bends away from
//   the pole with a positive hinge angle (no hyperextension).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace synth {

struct TwoBoneIk {
  Eigen::Matrix3d upper = Eigen::Matrix3d::Identity();  // world rotation of the upper bone (rest -> posed)
  Eigen::Matrix3d lower = Eigen::Matrix3d::Identity();  // world rotation of the lower bone
  Eigen::Vector3d elbow = Eigen::Vector3d::Zero();
  Eigen::Vector3d end = Eigen::Vector3d::Zero();        // where the chain's end lands
  bool reached = false;                                 // end == target
};

TwoBoneIk solve_two_bone_ik(const Eigen::Vector3d& root, double a, double b, const Eigen::Vector3d& rest_dir,
                            const Eigen::Vector3d& rest_hinge, const Eigen::Vector3d& target, const Eigen::Vector3d& pole);

// The rotation taking the orthonormal frame (x0, y0, x0 x y0) to (x1, y1, x1 x y1); y's are made
// orthogonal to the x's first.
Eigen::Matrix3d frame_rotation(const Eigen::Vector3d& x0, const Eigen::Vector3d& y0, const Eigen::Vector3d& x1,
                               const Eigen::Vector3d& y1);

}  // namespace synth
