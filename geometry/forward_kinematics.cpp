#include "geometry/forward_kinematics.h"

#include "geometry/rotation.h"

#include <stdexcept>
#include <string>

namespace geo {

void forward_kinematics(const std::vector<int>& parents, const Eigen::MatrixX4d& Q,
                        const Eigen::MatrixX3d& L, Matrix3dList& R, Eigen::MatrixX3d& P) {
  const int J = static_cast<int>(parents.size());
  if (J == 0 || Q.rows() % J != 0 || L.rows() != Q.rows())
    throw std::invalid_argument("forward_kinematics: Q has " + std::to_string(Q.rows()) + " rows, L " +
                                std::to_string(L.rows()) + ", for " + std::to_string(J) + " joints");
  const int T = static_cast<int>(Q.rows()) / J;
  R.resize(static_cast<size_t>(T) * J);
  P.resize(static_cast<Eigen::Index>(T) * J, 3);
  for (int t = 0; t < T; ++t) {
    const int b = t * J;
    for (int j = 0; j < J; ++j) {
      const Eigen::Matrix3d Rl = quat_to_matrix(quat_from_row(Q.row(b + j).transpose()));
      const int p = parents[j];
      if (p < 0) {
        R[b + j] = Rl;
        P.row(b + j) = L.row(b + j);
      } else {
        R[b + j] = R[b + p] * Rl;
        P.row(b + j) = P.row(b + p) + (R[b + p] * L.row(b + j).transpose()).transpose();
      }
    }
  }
}

void forward_kinematics(const Skeleton& s, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root,
                        Matrix3dList& R, Eigen::MatrixX3d& P) {
  const int J = s.joint_count();
  const int T = static_cast<int>(root.rows());
  if (Q.rows() != static_cast<Eigen::Index>(T) * J)
    throw std::invalid_argument("forward_kinematics: Q has " + std::to_string(Q.rows()) + " rows, expected " +
                                std::to_string(T) + " frames x " + std::to_string(J) + " joints");
  Eigen::MatrixX3d L(static_cast<Eigen::Index>(T) * J, 3);
  for (int t = 0; t < T; ++t) {
    L.middleRows(static_cast<Eigen::Index>(t) * J, J) = s.offsets;
    if (s.parents[0] < 0) L.row(static_cast<Eigen::Index>(t) * J) = root.row(t);
  }
  forward_kinematics(s.parents, Q, L, R, P);
}

Eigen::MatrixX4d identity_rotations(int frames, int joints) {
  Eigen::MatrixX4d Q = Eigen::MatrixX4d::Zero(static_cast<Eigen::Index>(frames) * joints, 4);
  Q.col(0).setOnes();
  return Q;
}

}  // namespace geo
