#include "geometry/normals.h"

#include <cmath>

namespace geo {

Eigen::MatrixX3d face_normals(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F) {
  Eigen::MatrixX3d N(F.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double l = n.norm();
    N.row(f) = l > 0 ? Eigen::RowVector3d(n.transpose() / l) : Eigen::RowVector3d::Zero();
  }
  return N;
}

Eigen::MatrixX3d vertex_normals(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F) {
  const Eigen::MatrixX3d FN = face_normals(V, F);
  Eigen::MatrixX3d N = Eigen::MatrixX3d::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = V.row(F(f, k));
      const Eigen::Vector3d e1 = V.row(F(f, (k + 1) % 3)).transpose() - p;
      const Eigen::Vector3d e2 = V.row(F(f, (k + 2) % 3)).transpose() - p;
      const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
      N.row(F(f, k)) += angle * FN.row(f);
    }
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const double l = N.row(v).norm();
    if (l > 0) N.row(v) /= l;
  }
  return N;
}

}  // namespace geo
