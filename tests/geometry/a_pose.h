// A T-posed test character turned into an A-posed one: its arms lowered by skinning, and that
// pose made its rest pose (for the A-pose conversion tests).
#pragma once

#include "geometry/character.h"
#include "geometry/forward_kinematics.h"
#include "geometry/rotation.h"
#include "geometry/skinning.h"

#include <Eigen/Geometry>

namespace geo_test {

// The upper arms are turned down by `degrees` about the forward axis. Returns the finalised
// character; `error` (if given) gets finalize_character's message.
inline geo::Character a_posed(const geo::Character& t, double degrees, std::string* error = nullptr) {
  using namespace geo;
  Eigen::MatrixX4d Q = identity_rotations(1, kMixamoJoints);
  const double a = degrees * M_PI / 180;
  Q.row(LeftArm) = quat_to_row(Eigen::Quaterniond(Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitZ()))).transpose();
  Q.row(RightArm) = quat_to_row(Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()))).transpose();
  Matrix3dList R;
  Eigen::MatrixX3d P;
  forward_kinematics(t.skeleton, Q, t.skeleton.offsets.row(0), R, P);
  Character c = t;
  c.V = linear_blend_skinning(t.V, t.W, rest_joint_positions(t.skeleton), R, P);
  Eigen::MatrixX3d off(kMixamoJoints, 3);
  for (int k = 0; k < kMixamoJoints; ++k) {
    const int p = mixamo_parents()[size_t(k)];
    off.row(k) = P.row(k) - (p >= 0 ? Eigen::RowVector3d(P.row(p)) : Eigen::RowVector3d::Zero());
  }
  c.skeleton = make_mixamo_skeleton(off);
  c.warnings.clear();
  const std::string e = finalize_character(c);
  if (error) *error = e;
  return c;
}

}  // namespace geo_test
