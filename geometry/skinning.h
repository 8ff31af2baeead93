// Linear blend skinning.
//
// Legend: V vertices, J joints, T frames.
//   V0     V x 3    rest vertices
//   W      V x J    skinning weights (rows sum to one)
//   P0     J x 3    rest world joint positions
//   R, P   from forward_kinematics for one frame (J rotations, J x 3 positions)
//
// Joint j moves a rest point x to G_j(x) = R_j (x - P0_j) + P_j (the rest world rotations are
// the identity: offsets are world-aligned). A vertex goes to sum_j W(v,j) G_j(V0_v).
#pragma once

#include "geometry/forward_kinematics.h"

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace geo {

// Plain version: loop over vertices and joints with nonzero weight. Frame f of a clip is
// R[f*J .. f*J+J-1], P.middleRows(f*J, J).
Eigen::MatrixX3d linear_blend_skinning(const Eigen::MatrixX3d& V0, const Eigen::MatrixXd& W,
                                       const Eigen::MatrixX3d& P0, const Matrix3dList& R,
                                       const Eigen::MatrixX3d& P, int frame = 0);

// The mesh X that skinning with the inverse maps G_j^-1 takes to V: per vertex,
// sum_j W(v,j) G_j^-1(X_v) = V_v, solved exactly (the blended inverse map is affine,
// A x + b with A = sum_j W(v,j) R_j^T). A character file whose rest mesh was made by skinning
// an original mesh X0 into another pose (a DCC tool's A-pose export of a T-posed character)
// gives X0 back, where skinning V forward with G would not: a blend of rotations is not the
// inverse of the blend of their inverses, which shows where the weights blend (the shoulders).
// A vertex whose A is singular (weights on opposite turns cancelling) is skinned forward with G
// instead. Arguments as linear_blend_skinning's.
Eigen::MatrixX3d unskin_inverse(const Eigen::MatrixX3d& V, const Eigen::MatrixXd& W, const Eigen::MatrixX3d& P0,
                                const Matrix3dList& R, const Eigen::MatrixX3d& P, int frame = 0);

// Fast version as one product (libigl's lbs_matrix): M (V x 4J) with M(v, 4j+k) =
// W(v,j) * [V0_v, 1]_k, built once; per frame, posed = M * A with A (4J x 3) stacking the
// transposed affine maps [R_j | P_j - R_j P0_j]^T.
Eigen::MatrixXd lbs_matrix(const Eigen::MatrixX3d& V0, const Eigen::MatrixXd& W);
// The same matrix stored sparse (row-major, only nonzero weights): skin weights have 2 to 4
// nonzeros of 22 per vertex, so M_sparse * A is several times faster than the dense product.
Eigen::SparseMatrix<double, Eigen::RowMajor> lbs_matrix_sparse(const Eigen::MatrixX3d& V0, const Eigen::MatrixXd& W);
Eigen::MatrixXd lbs_transforms(const Eigen::MatrixX3d& P0, const Matrix3dList& R,
                               const Eigen::MatrixX3d& P, int frame = 0);

}  // namespace geo
