#include "geometry/character_convention.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace geo {

void to_rest_convention(Character& c, const ConventionOptions& o, std::vector<std::string>& warnings) {
  const std::string& src = c.source.empty() ? c.name : c.source;
  Eigen::MatrixX3d P = rest_joint_positions(c.skeleton);
  // Rotation into Y up, +X left.
  Eigen::Vector3d up = (P.row(Head) - P.row(Hips)).transpose();
  Eigen::Vector3d across = (P.row(LeftArm) - P.row(RightArm)).transpose();
  if (up.norm() > 0 && across.norm() > 0) {
    up.normalize();
    across = (across - across.dot(up) * up).normalized();
    Eigen::Matrix3d R;  // rows: the new axes in old coordinates
    R.row(0) = across.transpose();
    R.row(1) = up.transpose();
    R.row(2) = across.cross(up).transpose();
    const double angle = std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI;
    if (angle > o.axis_tolerance_deg) {
      c.V = (c.V * R.transpose()).eval();
      c.skeleton.offsets = (c.skeleton.offsets * R.transpose()).eval();
      P = rest_joint_positions(c.skeleton);
      warnings.push_back(src + ": rotated by " + std::to_string(angle) +
                         " degrees into the Y-up, +Z-facing convention (up from Hips->Head, left from the arms)");
    }
  }
  // Units.
  const double h = c.V.col(1).maxCoeff() - c.V.col(1).minCoeff();
  double scale = o.unit_scale;
  if (scale == 0.0) {
    scale = 1.0;
    if (h < o.meters_below) {
      scale = 100.0;
      warnings.push_back(src + ": the mesh is " + std::to_string(h) + " units tall; taken as metres and scaled to cm");
    }
  }
  if (scale != 1.0) {
    c.V *= scale;
    c.skeleton.offsets *= scale;
    P *= scale;
  }
  // Floor and hips placement: translate the whole character (the root offset carries it).
  const Eigen::RowVector3d shift(-P(Hips, 0), -c.V.col(1).minCoeff(), -P(Hips, 2));
  c.V.rowwise() += shift;
  c.skeleton.offsets.row(0) += shift;
  if (o.warn_if_not_t_pose) {
    for (int side = 0; side < 2; ++side) {
      const int a = side ? RightArm : LeftArm, hnd = side ? RightHand : LeftHand;
      const Eigen::Vector3d d = (P.row(hnd) - P.row(a)).transpose();
      const double elev = std::asin(std::clamp(d.y() / std::max(d.norm(), 1e-12), -1.0, 1.0)) * 180.0 / M_PI;
      if (std::abs(elev) > 20.0) {
        warnings.push_back(src + ": the " + std::string(side ? "right" : "left") + " arm is " + std::to_string(elev) +
                           " degrees off horizontal: the rest pose is not a T-pose");
        break;
      }
    }
  }
}

}  // namespace geo
