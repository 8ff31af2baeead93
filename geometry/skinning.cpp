#include "geometry/skinning.h"

#include <Eigen/LU>

#include <cmath>

#include <stdexcept>
#include <string>
#include <vector>

namespace geo {

namespace {
void check_frame(const Eigen::MatrixX3d& P0, const Matrix3dList& R, const Eigen::MatrixX3d& P, int frame) {
  const Eigen::Index J = P0.rows();
  if (frame < 0 || static_cast<Eigen::Index>(R.size()) < (frame + 1) * J || P.rows() < (frame + 1) * J)
    throw std::invalid_argument("skinning: frame " + std::to_string(frame) + " out of range for " +
                                std::to_string(R.size()) + " transforms of " + std::to_string(J) + " joints");
}

// Rest point x of vertex v moved by its joints' maps G_j of frame offset b: sum_j W(v,j) G_j(x).
Eigen::Vector3d skin_vertex(const Eigen::Vector3d& x, const Eigen::MatrixXd& W, Eigen::Index v,
                            const Eigen::MatrixX3d& P0, const Matrix3dList& R, const Eigen::MatrixX3d& P,
                            Eigen::Index b) {
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  for (Eigen::Index j = 0; j < P0.rows(); ++j) {
    const double w = W(v, j);
    if (w == 0.0) continue;
    acc += w * (R[b + j] * (x - P0.row(j).transpose()) + P.row(b + j).transpose());
  }
  return acc;
}
}  // namespace

Eigen::MatrixX3d linear_blend_skinning(const Eigen::MatrixX3d& V0, const Eigen::MatrixXd& W,
                                       const Eigen::MatrixX3d& P0, const Matrix3dList& R,
                                       const Eigen::MatrixX3d& P, int frame) {
  const Eigen::Index J = P0.rows();
  if (W.rows() != V0.rows() || W.cols() != J)
    throw std::invalid_argument("linear_blend_skinning: W is " + std::to_string(W.rows()) + "x" +
                                std::to_string(W.cols()) + ", expected " + std::to_string(V0.rows()) + "x" +
                                std::to_string(J));
  check_frame(P0, R, P, frame);
  const Eigen::Index b = static_cast<Eigen::Index>(frame) * J;
  Eigen::MatrixX3d out = Eigen::MatrixX3d::Zero(V0.rows(), 3);
  for (Eigen::Index v = 0; v < V0.rows(); ++v) out.row(v) = skin_vertex(V0.row(v).transpose(), W, v, P0, R, P, b).transpose();
  return out;
}

Eigen::MatrixX3d unskin_inverse(const Eigen::MatrixX3d& V, const Eigen::MatrixXd& W, const Eigen::MatrixX3d& P0,
                                const Matrix3dList& R, const Eigen::MatrixX3d& P, int frame) {
  const Eigen::Index J = P0.rows();
  if (W.rows() != V.rows() || W.cols() != J)
    throw std::invalid_argument("unskin_inverse: W is " + std::to_string(W.rows()) + "x" + std::to_string(W.cols()) +
                                ", expected " + std::to_string(V.rows()) + "x" + std::to_string(J));
  check_frame(P0, R, P, frame);
  const Eigen::Index b = static_cast<Eigen::Index>(frame) * J;
  Eigen::MatrixX3d out(V.rows(), 3);
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    // G_j^-1(x) = R_j^T (x - P_j) + P0_j, blended: A x + c.
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (Eigen::Index j = 0; j < J; ++j) {
      const double w = W(v, j);
      if (w == 0.0) continue;
      A += w * R[b + j].transpose();
      c += w * (P0.row(j).transpose() - R[b + j].transpose() * P.row(b + j).transpose());
    }
    const Eigen::Vector3d x = V.row(v).transpose();
    const double weight = W.row(v).sum();
    if (std::abs(A.determinant()) > 1e-6 * weight * weight * weight) {
      out.row(v) = A.partialPivLu().solve(x - c).transpose();
    } else {
      out.row(v) = skin_vertex(x, W, v, P0, R, P, b).transpose();
    }
  }
  return out;
}

Eigen::MatrixXd lbs_matrix(const Eigen::MatrixX3d& V0, const Eigen::MatrixXd& W) {
  if (W.rows() != V0.rows())
    throw std::invalid_argument("lbs_matrix: W has " + std::to_string(W.rows()) + " rows, V0 " +
                                std::to_string(V0.rows()));
  const Eigen::Index J = W.cols();
  Eigen::MatrixXd M(V0.rows(), 4 * J);
  for (Eigen::Index j = 0; j < J; ++j) {
    M.col(4 * j + 0) = W.col(j).cwiseProduct(V0.col(0));
    M.col(4 * j + 1) = W.col(j).cwiseProduct(V0.col(1));
    M.col(4 * j + 2) = W.col(j).cwiseProduct(V0.col(2));
    M.col(4 * j + 3) = W.col(j);
  }
  return M;
}

Eigen::SparseMatrix<double, Eigen::RowMajor> lbs_matrix_sparse(const Eigen::MatrixX3d& V0, const Eigen::MatrixXd& W) {
  if (W.rows() != V0.rows())
    throw std::invalid_argument("lbs_matrix_sparse: W has " + std::to_string(W.rows()) + " rows, V0 " +
                                std::to_string(V0.rows()));
  const Eigen::Index J = W.cols();
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<size_t>(V0.rows()) * 16);
  for (Eigen::Index v = 0; v < V0.rows(); ++v)
    for (Eigen::Index j = 0; j < J; ++j) {
      const double w = W(v, j);
      if (w == 0.0) continue;
      for (int k = 0; k < 3; ++k) trip.emplace_back(v, 4 * j + k, w * V0(v, k));
      trip.emplace_back(v, 4 * j + 3, w);
    }
  Eigen::SparseMatrix<double, Eigen::RowMajor> M(V0.rows(), 4 * J);
  M.setFromTriplets(trip.begin(), trip.end());
  return M;
}

Eigen::MatrixXd lbs_transforms(const Eigen::MatrixX3d& P0, const Matrix3dList& R, const Eigen::MatrixX3d& P,
                               int frame) {
  check_frame(P0, R, P, frame);
  const Eigen::Index J = P0.rows();
  const Eigen::Index b = static_cast<Eigen::Index>(frame) * J;
  Eigen::MatrixXd A(4 * J, 3);
  for (Eigen::Index j = 0; j < J; ++j) {
    const Eigen::Matrix3d& Rj = R[b + j];
    const Eigen::Vector3d tj = P.row(b + j).transpose() - Rj * P0.row(j).transpose();
    A.block(4 * j, 0, 3, 3) = Rj.transpose();
    A.row(4 * j + 3) = tj.transpose();
  }
  return A;
}

}  // namespace geo
