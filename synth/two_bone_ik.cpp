#include "synth/two_bone_ik.h"

#include <algorithm>
#include <cmath>

namespace synth {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Matrix3d frame_rotation(const Vector3d& x0, const Vector3d& y0, const Vector3d& x1, const Vector3d& y1) {
  auto frame = [](const Vector3d& x, const Vector3d& y) {
    const Vector3d e1 = x.normalized();
    const Vector3d e2 = (y - y.dot(e1) * e1).normalized();
    Matrix3d M;
    M << e1, e2, e1.cross(e2);
    return M;
  };
  return frame(x1, y1) * frame(x0, y0).transpose();
}

TwoBoneIk solve_two_bone_ik(const Vector3d& root, double a, double b, const Vector3d& rest_dir, const Vector3d& rest_hinge,
                            const Vector3d& target, const Vector3d& pole) {
  TwoBoneIk r;
  Vector3d to = target - root;
  double d = to.norm();
  const Vector3d u = d > 1e-9 ? Vector3d(to / d) : Vector3d(rest_dir.normalized());
  const double dmin = std::abs(a - b) + 1e-6, dmax = a + b - 1e-6;
  r.reached = d >= dmin && d <= dmax;
  d = std::clamp(d, dmin, dmax);
  Vector3d v = pole - pole.dot(u) * u;
  if (v.norm() < 1e-9) {  // pole along the line: any orthogonal direction
    v = u.unitOrthogonal();
  }
  v.normalize();
  const double cos_alpha = std::clamp((a * a + d * d - b * b) / (2 * a * d), -1.0, 1.0);
  const double sin_alpha = std::sqrt(1 - cos_alpha * cos_alpha);
  r.elbow = root + a * (cos_alpha * u + sin_alpha * v);
  r.end = root + d * u;
  const Vector3d hinge = v.cross(u).normalized();
  r.upper = frame_rotation(rest_dir, rest_hinge, r.elbow - root, hinge);
  r.lower = frame_rotation(rest_dir, rest_hinge, r.end - r.elbow, hinge);
  return r;
}

}  // namespace synth
