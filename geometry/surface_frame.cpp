#include "geometry/surface_frame.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace geo {

Eigen::Vector3d surface_point(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, int f, const Eigen::Vector3d& b) {
  if (f < 0 || f >= F.rows()) throw std::invalid_argument("surface_point: triangle " + std::to_string(f) + " out of range");
  return b[0] * V.row(F(f, 0)).transpose() + b[1] * V.row(F(f, 1)).transpose() + b[2] * V.row(F(f, 2)).transpose();
}

Eigen::Vector3d surface_normal(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::MatrixX3d& N, int f,
                               const Eigen::Vector3d& b) {
  if (f < 0 || f >= F.rows()) throw std::invalid_argument("surface_normal: triangle " + std::to_string(f) + " out of range");
  if (N.rows() == V.rows()) {
    const Eigen::Vector3d n =
        b[0] * N.row(F(f, 0)).transpose() + b[1] * N.row(F(f, 1)).transpose() + b[2] * N.row(F(f, 2)).transpose();
    const double l = n.norm();
    if (l > 1e-9) return n / l;
  }
  const Eigen::Vector3d a = V.row(F(f, 0)), p = V.row(F(f, 1)), c = V.row(F(f, 2));
  const Eigen::Vector3d n = (p - a).cross(c - a);
  const double l = n.norm();
  return l > 0 ? Eigen::Vector3d(n / l) : Eigen::Vector3d::UnitY();
}

Eigen::Matrix3d tangent_frame(const Eigen::Vector3d& n, const Eigen::Vector3d& bone, const Eigen::Vector3d& fallback) {
  auto project = [&](const Eigen::Vector3d& d) { return Eigen::Vector3d(d - d.dot(n) * n); };
  Eigen::Vector3d t1 = project(bone);
  const double bn = bone.norm();
  if (!(t1.norm() > 1e-6 * std::max(bn, 1e-300))) t1 = project(fallback);
  if (!(t1.norm() > 1e-6)) t1 = project(Eigen::Vector3d::UnitX());
  if (!(t1.norm() > 1e-6)) t1 = project(Eigen::Vector3d::UnitZ());
  t1.normalize();
  Eigen::Matrix3d T;
  T.col(0) = t1;
  T.col(1) = n.cross(t1);
  T.col(2) = n;
  return T;
}

Eigen::Matrix3d surface_frame(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::MatrixX3d& N, int f,
                              const Eigen::Vector3d& b, const Eigen::Vector3d& bone, const Eigen::Vector3d& fallback) {
  return tangent_frame(surface_normal(V, F, N, f, b), bone, fallback);
}

}  // namespace geo
