#include "geometry/segment_axes.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace geo {

namespace {
// The child that carries a joint's axis, -1 for leaves.
int axis_child(int j) {
  switch (j) {
    case Hips: return Spine;
    case Spine2: return Neck;
    case Head: case LeftHand: case RightHand: case LeftToeBase: case RightToeBase: return -1;
    default: {
      for (int k = j + 1; k < kMixamoJoints; ++k)
        if (mixamo_parents()[k] == j) return k;
      return -1;
    }
  }
}
}  // namespace

Eigen::VectorXd leaf_extents(const Character& c) {
  if (c.rest_joints.rows() != kMixamoJoints || c.vertex_segment.size() != c.V.rows())
    throw std::invalid_argument("leaf_extents: run finalize_character first");
  Eigen::VectorXd e = Eigen::VectorXd::Zero(kMixamoJoints);
  for (int j = 0; j < kMixamoJoints; ++j) {
    if (axis_child(j) >= 0) continue;
    const Eigen::RowVector3d pj = c.rest_joints.row(j);
    const Eigen::RowVector3d u = (pj - c.rest_joints.row(mixamo_parents()[j])).normalized();
    const bool toe = j == LeftToeBase || j == RightToeBase;
    double best = 0;
    for (Eigen::Index v = 0; v < c.V.rows(); ++v) {
      if ((toe ? c.vertex_joint[v] : c.vertex_segment[v]) != j) continue;
      best = std::max(best, (c.V.row(v) - pj).dot(u));
    }
    e[j] = best;
  }
  return e;
}

void segment_axes(const Eigen::MatrixX3d& P, const Eigen::VectorXd& extents, Eigen::MatrixX3d& start,
                  Eigen::MatrixX3d& end) {
  if (P.rows() != kMixamoJoints || extents.size() != kMixamoJoints)
    throw std::invalid_argument("segment_axes: needs 22 joint positions and 22 extents, got " +
                                std::to_string(P.rows()) + " and " + std::to_string(extents.size()));
  start = P;
  end.resize(kMixamoJoints, 3);
  for (int j = 0; j < kMixamoJoints; ++j) {
    const int c = axis_child(j);
    if (c >= 0) {
      end.row(j) = P.row(c);
    } else {
      const Eigen::RowVector3d d = P.row(j) - P.row(mixamo_parents()[j]);
      const double n = d.norm();
      end.row(j) = n > 0 ? Eigen::RowVector3d(P.row(j) + extents[j] * d / n) : Eigen::RowVector3d(P.row(j));
    }
  }
}

Eigen::Vector3d facing_direction(const Eigen::MatrixX3d& P, const Eigen::Vector3d& up_in) {
  const Eigen::Vector3d up = up_in.normalized();
  Eigen::Vector3d across = (P.row(LeftArm) - P.row(RightArm) + P.row(LeftUpLeg) - P.row(RightUpLeg)).transpose();
  across -= across.dot(up) * up;
  const double n = across.norm();
  if (!(n > 0)) return Eigen::Vector3d::UnitZ();
  return (across / n).cross(up);
}

Eigen::Vector3d sensor_ray_direction(const Eigen::Vector3d& bone, const Eigen::Vector3d& forward, double phi,
                                     const Eigen::Vector3d& up, double parallel_cos) {
  const Eigen::Vector3d b = bone.normalized();
  Eigen::Vector3d f = forward.normalized();
  if (std::abs(f.dot(b)) > parallel_cos) f = up.normalized();
  f -= f.dot(b) * b;
  if (!(f.norm() > 1e-9)) {  // up parallel too: any perpendicular
    f = b.cross(std::abs(b.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY());
  }
  f.normalize();
  return std::cos(phi) * f + std::sin(phi) * f.cross(b);
}

}  // namespace geo
