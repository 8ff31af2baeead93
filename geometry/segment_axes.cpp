#include "geometry/segment_axes.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace geo {

int bone_axis_child(int j) {
  switch (j) {
    case Hips: return Spine;
    case Spine2: return Neck;
    case Head: case LeftHand: case RightHand: case LeftToeBase: case RightToeBase: return -1;
    default: return j + 1;  // the next joint down each chain of the 22-joint order
  }
}

void bone_axis(const Character& c, int j, Eigen::Vector3d& start, Eigen::Vector3d& end) {
  if (c.rest_joints.rows() != kMixamoJoints || c.vertex_segment.size() != c.V.rows() || j < 0 || j >= kMixamoJoints)
    throw std::invalid_argument("bone_axis: joint " + std::to_string(j) + " of a character not finalised (run finalize_character)");
  start = c.rest_joints.row(j).transpose();
  const int child = bone_axis_child(j);
  if (child >= 0) {
    end = c.rest_joints.row(child).transpose();
    return;
  }
  const Eigen::Vector3d dir = (start - c.rest_joints.row(c.skeleton.parents[j]).transpose()).normalized();
  const int segment = segment_of_joint(j);
  double extent = 0;
  for (int v = 0; v < c.vertex_count(); ++v)
    if (c.vertex_segment[v] == segment) extent = std::max(extent, (c.V.row(v).transpose() - start).dot(dir));
  if (extent == 0) {
    const BodyPart part = body_part_of_joint(j);
    for (int v = 0; v < c.vertex_count(); ++v)
      if (c.vertex_part[v] == int(part)) extent = std::max(extent, (c.V.row(v).transpose() - start).dot(dir));
  }
  end = start + extent * dir;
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
