// Forward kinematics of a whole clip.
//
// Legend: T frames, J joints.
//   Q      T*J x 4  local joint rotations (w, x, y, z), row t*J + j
//   L      T*J x 3  local joint translations (the joint's position in its parent's frame)
//   root   T x 3    world position of the root joint per frame
//   R      T*J      world rotations (3x3), entry t*J + j
//   P      T*J x 3  world joint positions, row t*J + j
//
// World rotation of j = R_parent * Q_j; world position of j = P_parent + R_parent * L_j;
// the root's world rotation is Q_root and its position L_root (or root).
#pragma once

#include "geometry/skeleton.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/StdVector>

#include <vector>

namespace geo {

using Matrix3dList = std::vector<Eigen::Matrix3d>;

// General form: per-frame local translations (BVH files with position channels on any joint).
void forward_kinematics(const std::vector<int>& parents, const Eigen::MatrixX4d& Q,
                        const Eigen::MatrixX3d& L, Matrix3dList& R, Eigen::MatrixX3d& P);

// Skeleton form: local translations are the rest offsets, except the root's, which is
// root.row(t) (absolute, the Mixamo convention: the root OFFSET is not added).
void forward_kinematics(const Skeleton& skeleton, const Eigen::MatrixX4d& Q,
                        const Eigen::MatrixX3d& root, Matrix3dList& R, Eigen::MatrixX3d& P);

// Identity rotations for T frames of J joints (T*J x 4).
Eigen::MatrixX4d identity_rotations(int frames, int joints);

}  // namespace geo
