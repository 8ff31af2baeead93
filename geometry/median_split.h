// What the box trees of geometry/ (aabb_tree.h, closest_point.h, winding_number.h) share, in one
// place: how they divide their triangles (each node of more than `leaf_size` triangles splits at
// the median of their centroids along the widest axis of the centroids' bounds), and their leaf
// boxes. The trees keep their own node data (boxes, labels, far-field sums) beside this shape.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace geo {

struct SplitNode {
  int first = 0, count = 0;  // leaf: its range of `order`; count 0 marks an inner node
  int right = 0;             // inner node: the index of its right child (its left child is the next node)
};

// The nodes in depth-first order, over `order` (indices into `centroids`), which is permuted so
// that every leaf's triangles are one range of it. Empty for an empty `order`.
std::vector<SplitNode> median_split(std::vector<int>& order, const std::vector<Eigen::Vector3d>& centroids,
                                    int leaf_size);

// Grows the box [lo, hi] to hold triangle f's three corners (the trees' leaf boxes).
inline void grow_box(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, int f, Eigen::Vector3d& lo,
                     Eigen::Vector3d& hi) {
  for (int q = 0; q < 3; ++q) {
    lo = lo.cwiseMin(V.row(F(f, q)).transpose());
    hi = hi.cwiseMax(V.row(F(f, q)).transpose());
  }
}

}  // namespace geo
