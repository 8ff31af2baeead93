#include "geometry/rotation.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace geo {

std::array<std::array<Axis, 3>, 6> all_euler_axis_orders() {
  using A = Axis;
  return {{{A::X, A::Y, A::Z}, {A::X, A::Z, A::Y}, {A::Y, A::X, A::Z},
           {A::Y, A::Z, A::X}, {A::Z, A::X, A::Y}, {A::Z, A::Y, A::X}}};
}

bool parse_euler_axes(const std::string& text, std::array<Axis, 3>& out) {
  if (text.size() != 3) return false;
  std::array<Axis, 3> axes{};
  bool seen[3] = {false, false, false};
  for (int i = 0; i < 3; ++i) {
    const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(text[i])));
    if (c < 'X' || c > 'Z') return false;
    const int a = c - 'X';
    if (seen[a]) return false;
    seen[a] = true;
    axes[i] = static_cast<Axis>(a);
  }
  out = axes;
  return true;
}

std::string euler_axes_name(const std::array<Axis, 3>& axes) {
  std::string s;
  for (Axis a : axes) s += static_cast<char>('X' + static_cast<int>(a));
  return s;
}

Eigen::Matrix3d axis_rotation(Axis axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d R;
  switch (axis) {
    case Axis::X: R << 1, 0, 0, 0, c, -s, 0, s, c; break;
    case Axis::Y: R << c, 0, s, 0, 1, 0, -s, 0, c; break;
    case Axis::Z: R << c, -s, 0, s, c, 0, 0, 0, 1; break;
  }
  return R;
}

Eigen::Matrix3d euler_to_matrix(const Eigen::Vector3d& angles, const EulerOrder& order) {
  const Eigen::Matrix3d R0 = axis_rotation(order.axes[0], angles[0]);
  const Eigen::Matrix3d R1 = axis_rotation(order.axes[1], angles[1]);
  const Eigen::Matrix3d R2 = axis_rotation(order.axes[2], angles[2]);
  return order.extrinsic ? Eigen::Matrix3d(R2 * R1 * R0) : Eigen::Matrix3d(R0 * R1 * R2);
}

// Intrinsic R = Ri(a) Rj(b) Rk(c) with (i, j, k) a permutation; s = +1 for cyclic (XYZ, YZX,
// ZXY), -1 otherwise. Then R(i,k) = s sin b, and a, c follow from the row i / column k
// entries (derived by expanding the product; checked in tests for every order).
Eigen::Vector3d matrix_to_euler(const Eigen::Matrix3d& R, const EulerOrder& order) {
  std::array<Axis, 3> ax = order.axes;
  if (order.extrinsic) std::swap(ax[0], ax[2]);  // extrinsic (i,j,k) == intrinsic (k,j,i)
  const int i = static_cast<int>(ax[0]), j = static_cast<int>(ax[1]), k = static_cast<int>(ax[2]);
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const double sb = std::clamp(s * R(i, k), -1.0, 1.0);
  double a, b, c;
  // cos b from the two entries that carry it; robust where sb is rounded near +-1.
  const double cb = std::hypot(R(i, i), R(i, j));
  if (cb > 1e-10) {
    a = std::atan2(-s * R(j, k), R(k, k));
    b = std::atan2(sb, cb);
    c = std::atan2(-s * R(i, j), R(i, i));
  } else {
    // Gimbal lock: R = Ri(a) Rj(b) with c = 0; column j of R is Ri(a) e_j.
    b = sb > 0 ? M_PI / 2 : -M_PI / 2;
    c = 0.0;
    a = std::atan2(s * R(k, j), R(j, j));
  }
  Eigen::Vector3d out(a, b, c);
  if (order.extrinsic) std::swap(out[0], out[2]);
  return out;
}

Eigen::Matrix3d quat_to_matrix(const Eigen::Quaterniond& q) {
  return q.normalized().toRotationMatrix();
}

Eigen::Quaterniond matrix_to_quat(const Eigen::Matrix3d& R) {
  // Shepperd: pick the largest of (trace, R00, R11, R22) to divide by.
  const double tr = R.trace();
  double w, x, y, z;
  if (tr >= R(0, 0) && tr >= R(1, 1) && tr >= R(2, 2)) {
    const double r = std::sqrt(std::max(0.0, 1.0 + tr));
    const double f = 0.5 / r;
    w = 0.5 * r;
    x = (R(2, 1) - R(1, 2)) * f;
    y = (R(0, 2) - R(2, 0)) * f;
    z = (R(1, 0) - R(0, 1)) * f;
  } else if (R(0, 0) >= R(1, 1) && R(0, 0) >= R(2, 2)) {
    const double r = std::sqrt(std::max(0.0, 1.0 + R(0, 0) - R(1, 1) - R(2, 2)));
    const double f = 0.5 / r;
    x = 0.5 * r;
    w = (R(2, 1) - R(1, 2)) * f;
    y = (R(0, 1) + R(1, 0)) * f;
    z = (R(0, 2) + R(2, 0)) * f;
  } else if (R(1, 1) >= R(2, 2)) {
    const double r = std::sqrt(std::max(0.0, 1.0 - R(0, 0) + R(1, 1) - R(2, 2)));
    const double f = 0.5 / r;
    y = 0.5 * r;
    w = (R(0, 2) - R(2, 0)) * f;
    x = (R(0, 1) + R(1, 0)) * f;
    z = (R(1, 2) + R(2, 1)) * f;
  } else {
    const double r = std::sqrt(std::max(0.0, 1.0 - R(0, 0) - R(1, 1) + R(2, 2)));
    const double f = 0.5 / r;
    z = 0.5 * r;
    w = (R(1, 0) - R(0, 1)) * f;
    x = (R(0, 2) + R(2, 0)) * f;
    y = (R(1, 2) + R(2, 1)) * f;
  }
  Eigen::Quaterniond q(w, x, y, z);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

Eigen::Quaterniond axis_angle_to_quat(const Eigen::Vector3d& aa) {
  const double angle = aa.norm();
  if (angle < 1e-12) {
    // First-order: q = (1, aa/2), normalised.
    Eigen::Quaterniond q(1.0, 0.5 * aa.x(), 0.5 * aa.y(), 0.5 * aa.z());
    return q.normalized();
  }
  const Eigen::Vector3d axis = aa / angle;
  const double s = std::sin(0.5 * angle);
  return Eigen::Quaterniond(std::cos(0.5 * angle), s * axis.x(), s * axis.y(), s * axis.z());
}

Eigen::Matrix3d axis_angle_to_matrix(const Eigen::Vector3d& aa) {
  return quat_to_matrix(axis_angle_to_quat(aa));
}

Eigen::Vector3d quat_to_axis_angle(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;  // small angle: angle ~ 2|v|
  const double angle = 2.0 * std::atan2(s, q.w());
  return v * (angle / s);
}

Eigen::Vector3d matrix_to_axis_angle(const Eigen::Matrix3d& R) {
  return quat_to_axis_angle(matrix_to_quat(R));
}

Eigen::Quaterniond slerp(const Eigen::Quaterniond& q0_in, const Eigen::Quaterniond& q1_in, double t) {
  const Eigen::Quaterniond q0 = q0_in.normalized();
  Eigen::Quaterniond q1 = q1_in.normalized();
  double d = q0.coeffs().dot(q1.coeffs());
  if (d < 0) {
    q1.coeffs() = -q1.coeffs();
    d = -d;
  }
  d = std::min(d, 1.0);
  const double theta = std::acos(d);
  Eigen::Vector4d c;
  if (theta < 1e-6) {
    c = (1 - t) * q0.coeffs() + t * q1.coeffs();
  } else {
    const double st = std::sin(theta);
    c = (std::sin((1 - t) * theta) / st) * q0.coeffs() + (std::sin(t * theta) / st) * q1.coeffs();
  }
  Eigen::Quaterniond q;
  q.coeffs() = c.normalized();
  return q;
}

Eigen::Matrix<double, 6, 1> matrix_to_rot6d(const Eigen::Matrix3d& R) {
  Eigen::Matrix<double, 6, 1> r;
  r << R.col(0), R.col(1);
  return r;
}

namespace {
// Any unit vector orthogonal to unit vector a.
Eigen::Vector3d any_orthogonal(const Eigen::Vector3d& a) {
  const Eigen::Vector3d e = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return a.cross(e).normalized();
}
}  // namespace

Eigen::Matrix3d rot6d_to_matrix(const Eigen::Matrix<double, 6, 1>& r) {
  const Eigen::Vector3d a1 = r.head<3>(), a2 = r.tail<3>();
  const double n1 = a1.norm();
  const Eigen::Vector3d b1 = n1 > 1e-12 ? Eigen::Vector3d(a1 / n1) : Eigen::Vector3d::UnitX();
  Eigen::Vector3d u = a2 - b1.dot(a2) * b1;
  const double n2 = u.norm();
  const Eigen::Vector3d b2 = n2 > 1e-12 ? Eigen::Vector3d(u / n2) : any_orthogonal(b1);
  Eigen::Matrix3d R;
  R.col(0) = b1;
  R.col(1) = b2;
  R.col(2) = b1.cross(b2);
  return R;
}

double rotation_angle_between(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return matrix_to_axis_angle(A.transpose() * B).norm();
}

std::optional<Eigen::Matrix4d> safe_inverse(const Eigen::Matrix4d& M) {
  if (!M.allFinite()) return std::nullopt;
  const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(M.topLeftCorner<3, 3>()).singularValues();
  if (!(s(0) > 0) || s(2) < 1e-9 * s(0)) return std::nullopt;
  Eigen::Matrix4d inverse = M.inverse();
  if (!inverse.allFinite()) return std::nullopt;
  return inverse;
}

}  // namespace geo
