// What the box trees of geometry/ (aabb_tree.h, closest_point.h, winding_number.h) share, in one
// place: how they divide their triangles (each node of more than `leaf_size` triangles splits at
// the median of their centroids along the widest axis of the centroids' bounds), their leaf boxes,
// and, for the two trees that only need boxes (rays and closest points), the tree itself.
// The winding-number tree keeps its own node data (far-field sums) beside the split's shape.
#pragma once

#include <string>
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

// An axis-aligned box tree over some triangles of a mesh, leaves of up to 4 triangles. The nodes
// are in depth-first order: an inner node's left child is the next node, so a reverse sweep is
// bottom-up. refit() moves the boxes with the vertices (a posed mesh) without rebuilding.
class BoxTree {
 public:
  struct Node {
    Eigen::Vector3d lo, hi;
    int first = 0;  // leaf: first index into order(); inner: index of the right child
    int count = 0;  // leaf: number of triangles; 0 marks an inner node (left child = self + 1)
  };
  // Exactly the triangles listed in `faces` (rows of F). Throws std::invalid_argument, naming
  // `owner` (the tree that uses it), on a face or vertex index out of range.
  void build(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const std::vector<int>& faces,
             const std::string& owner);
  // Same triangles, moved vertices (same count, else std::invalid_argument naming `owner`).
  void refit(const Eigen::MatrixX3d& V, const std::string& owner);

  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<int>& order() const { return order_; }  // rows of F, leaf order
  const Eigen::MatrixX3d& V() const { return V_; }
  const Eigen::MatrixX3i& F() const { return F_; }

 private:
  void refit_all();

  Eigen::MatrixX3d V_;
  Eigen::MatrixX3i F_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

}  // namespace geo
