#include "formats/character_convention.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace geo {

bool parse_axis(const std::string& text, Eigen::Vector3d& axis) {
  std::string t = text;
  double sign = 1;
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) {
    sign = t[0] == '-' ? -1 : 1;
    t = t.substr(1);
  }
  if (t.size() != 1) return false;
  const char c = char(std::toupper(static_cast<unsigned char>(t[0])));
  if (c < 'X' || c > 'Z') return false;
  axis = Eigen::Vector3d::Zero();
  axis[c - 'X'] = sign;
  return true;
}

bool parse_units(const std::string& text, double& cm) {
  static const std::pair<const char*, double> named[] = {{"cm", 1.0}, {"m", 100.0}, {"mm", 0.1},
                                                         {"dm", 10.0}, {"in", 2.54}, {"ft", 30.48}};
  for (const auto& [name, value] : named)
    if (text == name) return cm = value, true;
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != 0 || !(x > 0) || !std::isfinite(x)) return false;
  cm = x;
  return true;
}

namespace {

std::string axis_name(const Eigen::Vector3d& v) {
  int k = 0;
  v.cwiseAbs().maxCoeff(&k);
  char buf[64];
  if (std::abs(std::abs(v[k]) - 1) < 1e-6)
    std::snprintf(buf, sizeof buf, "%c%c", v[k] < 0 ? '-' : '+', char('X' + k));
  else
    std::snprintf(buf, sizeof buf, "(%.2f %.2f %.2f)", v.x(), v.y(), v.z());
  return buf;
}

// The signed coordinate axis closest to v (v non-zero).
Eigen::Vector3d nearest_axis(const Eigen::Vector3d& v) {
  Eigen::Index k;
  v.cwiseAbs().maxCoeff(&k);
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  a[k] = v[k] > 0 ? 1 : -1;
  return a;
}

}  // namespace

Eigen::Matrix3d convention_rotation(const Eigen::Vector3d& up, const Eigen::Vector3d& across) {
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

Eigen::Matrix3d convention_rotation(const Eigen::MatrixX3d& P) {
  return convention_rotation(Eigen::Vector3d((P.row(Head) - P.row(Hips)).transpose()),
                             Eigen::Vector3d((P.row(LeftArm) - P.row(RightArm)).transpose()));
}

void to_rest_convention(Character& c, const ConventionOptions& o, std::vector<std::string>& warnings) {
  const std::string& src = c.source.empty() ? c.name : c.source;
  Eigen::MatrixX3d P = rest_joint_positions(c.skeleton);
  std::ostringstream assumed;
  // Rotation into Y up, +X left (facing +Z).
  Eigen::Vector3d up = (P.row(Head) - P.row(Hips)).transpose();
  Eigen::Vector3d across = (P.row(LeftArm) - P.row(RightArm)).transpose();
  Eigen::Vector3d given_up, given_forward;
  const bool have_up = !o.up.empty() && parse_axis(o.up, given_up);
  const bool have_forward = !o.forward.empty() && parse_axis(o.forward, given_forward);
  if (!o.up.empty() && !have_up) warnings.push_back(src + ": up axis '" + o.up + "' is not one of +X..-Z; ignored");
  if (!o.forward.empty() && !have_forward)
    warnings.push_back(src + ": forward axis '" + o.forward + "' is not one of +X..-Z; ignored");
  if (have_up) up = given_up;
  if (up.norm() > 0 && (across.norm() > 0 || have_forward)) {
    up.normalize();
    if (have_forward) {
      Eigen::Vector3d f = given_forward - given_forward.dot(up) * up;
      if (f.norm() < 1e-6) {
        warnings.push_back(src + ": forward " + o.forward + " is along the up axis; facing found from the arms instead");
      } else {
        across = up.cross(f.normalized());  // left = up x forward
        // Arms that point the other way mean the named facing is behind the character.
        const Eigen::Vector3d arms = (P.row(LeftArm) - P.row(RightArm)).transpose();
        if (arms.norm() > 0 && arms.normalized().dot(across) < -0.5)
          warnings.push_back(src + ": the given forward " + o.forward +
                             " has the character's left arm on its right: is the facing (or the joint naming) mirrored?");
      }
    }
    const Eigen::Matrix3d R = convention_rotation(up, across);
    assumed << "up " << axis_name(R.row(1).transpose()) << (have_up ? " (given)" : " (Hips->Head)") << ", facing "
            << axis_name(R.row(2).transpose()) << (have_forward ? " (given)" : " (from the arms)");
    if (!R.isIdentity()) {
      const double angle = std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI;
      c.V = (c.V * R.transpose()).eval();
      c.skeleton.offsets = (c.skeleton.offsets * R.transpose()).eval();
      P = rest_joint_positions(c.skeleton);
      warnings.push_back(src + ": rotated by " + std::to_string(angle) + " degrees into the Y-up, +Z-facing convention (" +
                         assumed.str() + ")");
    }
  }
  // Units.
  const double h = c.V.col(1).maxCoeff() - c.V.col(1).minCoeff();
  double scale = o.unit_scale;
  if (scale == 0.0) {
    scale = 1.0;
    if (h < o.meters_below) {
      scale = 100.0;
      if (!o.format_in_metres)
        warnings.push_back(src + ": the mesh is " + std::to_string(h) + " units tall; taken as metres and scaled to cm");
    } else if (o.format_in_metres) {
      warnings.push_back(src + ": the mesh is " + std::to_string(h) +
                         " units tall, so its units are taken as cm, though the format's unit is the metre (--units sets them)");
    }
    assumed << "; units " << (scale == 100.0 ? "m" : "cm") << " (from the height, " << h << " units)";
  } else {
    assumed << "; " << scale << " cm per unit (given)";
  }
  c.assumed = assumed.str();
  if (scale != 1.0) {
    c.V *= scale;
    c.skeleton.offsets *= scale;
    P *= scale;
  }
  // Floor and hips placement: translate the whole character (the root offset carries it).
  const Eigen::RowVector3d shift(-P(Hips, 0), -c.V.col(1).minCoeff(), -P(Hips, 2));
  c.V.rowwise() += shift;
  c.skeleton.offsets.row(0) += shift;
  if (o.warn_if_not_t_pose && !o.t_pose) {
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
