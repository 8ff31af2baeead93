#pragma once
// Coarse differentiable ops for skeletons and skinned surfaces (docs/DESIGN.md section 3: forward
// kinematics along a chain and batched 3x3 transforms are single ops, so graphs stay small).
// They mirror the plain versions in geometry/ (forward_kinematics.h, skinning.h), which the
// tests of meshret/ check them against.
//
// Legend: [..] leading axes N (frames, batch), J joints, P points, W influences per point.

#include <vector>

#include "autograd/ops.h"

namespace ag {

// World transforms of a joint chain: local rotations [.., J, 3, 3], offsets [J, 3] (each joint's
// rest position in its parent's frame) and root positions [.., 3] -> [.., J, 3, 4], the world
// rotation (first three columns) and world position (last column) of every joint:
//   G_j = G_parent R_j,  x_j = x_parent + G_parent o_j;  G_root = R_root, x_root = root.
// parents[j] < j, -1 for the root (the root's offset is not used: root positions are absolute).
template <typename T>
Tensor<T> forward_kinematics(const Tensor<T>& local, const Tensor<T>& offsets, const Tensor<T>& root,
                             const std::vector<int>& parents);

// Linear blend skinning of rest points [P, 3] by world transforms [.., J, 3, 4] (from
// forward_kinematics) -> [.., P, 3]:
//   points:     y_p = sum_k w_pk (R_j (x_p - r_j) + t_j),  j = joints[p, k]
//   directions: y_p = sum_k w_pk R_j x_p
// rest_joints [J, 3] holds the rest world joint positions r_j (rest rotations are the identity);
// joints [P, W] and weights [P, W] the influences.
template <typename T>
Tensor<T> skin(const Tensor<T>& transforms, const Tensor<T>& rest_points, const Tensor<T>& rest_joints,
               const Index& joints, const Tensor<T>& weights, bool directions);

// Rotation matrices [.., 3, 3] from axis-angle vectors w [.., 3] (Rodrigues):
//   R = I + a W + b W^2,  W = [w]x,  theta = |w|,  a = sin(theta) / theta,  b = (1 - cos(theta)) / theta^2.
// a, b and the backward's a'/theta, b'/theta are even power series in theta, summed as series
// below theta = 1, so the op and its gradient are exact and finite at w = 0 (a refinement that
// starts from the identity starts there). Input rank >= 1.
template <typename T>
Tensor<T> axis_angle_to_matrix(const Tensor<T>& w);

// Solves A x = b for batches of 3x3 systems: A [.., 3, 3], b [.., 3] -> x [.., 3] (the same
// leading axes). Fails naming the batch when a matrix is singular.
template <typename T>
Tensor<T> solve3(const Tensor<T>& A, const Tensor<T>& b);

// One point seen from another's frame, for pairs of rows: frames [M, 3, 3], points [M, 3] and
// two indices of length Q -> [Q, 3], row q = frames[i_q]^-1 (points[j_q] - points[i_q]).
// The same numbers as solve3(index_select(frames, i), index_select(points, j) -
// index_select(points, i)), and the same gradients summed in the same order, but without those
// [Q, 3, 3] and [Q, 3] copies and their gradients: the DMI's pair vectors need a million pairs a
// training step.
// Fails naming the pair when a frame is singular.
template <typename T>
Tensor<T> relative_in_frame(const Tensor<T>& frames, const Tensor<T>& points, const Index& index_i,
                            const Index& index_j);

}  // namespace ag
