#include "geometry/character_convention.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace geo {

namespace {

// The signed coordinate axis closest to v (v non-zero).
Eigen::Vector3d nearest_axis(const Eigen::Vector3d& v) {
  Eigen::Index k;
  v.cwiseAbs().maxCoeff(&k);
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  a[k] = v[k] > 0 ? 1 : -1;
  return a;
}

}  // namespace

Eigen::Matrix3d convention_rotation(const Eigen::MatrixX3d& P) {
  const Eigen::Vector3d up = (P.row(Head) - P.row(Hips)).transpose();
  const Eigen::Vector3d across = (P.row(LeftArm) - P.row(RightArm)).transpose();
  if (up.norm() == 0 || across.norm() == 0) return Eigen::Matrix3d::Identity();
  // Files differ from the convention by a change of axes (Z up, facing -Y, ...), not by a few
  // degrees: a real character's head is forward of its hips (Ortiz leans 5 degrees), and
  // rotating that upright would lean the whole character back. So up and across are snapped to
  // the nearest coordinate axes.
  const Eigen::Vector3d up_axis = nearest_axis(up);
  const Eigen::Vector3d flat = across - across.dot(up_axis) * up_axis;
  if (flat.norm() < 1e-9 * across.norm()) return Eigen::Matrix3d::Identity();
  const Eigen::Vector3d across_axis = nearest_axis(flat);
  Eigen::Matrix3d R;  // rows: the new axes in old coordinates
  R.row(0) = across_axis.transpose();
  R.row(1) = up_axis.transpose();
  R.row(2) = across_axis.cross(up_axis).transpose();
  return R;
}

void to_rest_convention(Character& c, const ConventionOptions& o, std::vector<std::string>& warnings) {
  const std::string& src = c.source.empty() ? c.name : c.source;
  Eigen::MatrixX3d P = rest_joint_positions(c.skeleton);
  const Eigen::Matrix3d R = convention_rotation(P);
  if (!R.isIdentity()) {
    const double angle = std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI;
    c.V = (c.V * R.transpose()).eval();
    c.skeleton.offsets = (c.skeleton.offsets * R.transpose()).eval();
    P = rest_joint_positions(c.skeleton);
    warnings.push_back(src + ": rotated by " + std::to_string(angle) +
                       " degrees into the Y-up, +Z-facing convention (up from Hips->Head, left from the arms)");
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
