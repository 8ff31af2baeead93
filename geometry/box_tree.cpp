#include "geometry/box_tree.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace geo {

namespace {

int split(int begin, int end, std::vector<int>& order, const std::vector<Eigen::Vector3d>& c, int leaf_size,
          std::vector<SplitNode>& nodes) {
  const int self = static_cast<int>(nodes.size());
  nodes.push_back(SplitNode{});
  if (end - begin <= leaf_size) {
    nodes[self].first = begin;
    nodes[self].count = end - begin;
    return self;
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int i = begin; i < end; ++i) {
    lo = lo.cwiseMin(c[order[i]]);
    hi = hi.cwiseMax(c[order[i]]);
  }
  int axis;
  (hi - lo).maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                   [&](int a, int b) { return c[a][axis] < c[b][axis]; });
  split(begin, mid, order, c, leaf_size, nodes);
  const int right = split(mid, end, order, c, leaf_size, nodes);
  nodes[self].right = right;
  return self;
}

}  // namespace

std::vector<SplitNode> median_split(std::vector<int>& order, const std::vector<Eigen::Vector3d>& centroids,
                                    int leaf_size) {
  std::vector<SplitNode> nodes;
  nodes.reserve(2 * (order.size() / size_t(leaf_size) + 1));
  if (!order.empty()) split(0, static_cast<int>(order.size()), order, centroids, leaf_size, nodes);
  return nodes;
}

void BoxTree::build(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const std::vector<int>& faces,
                    const std::string& owner) {
  for (int f : faces) {
    if (f < 0 || f >= F.rows())
      throw std::invalid_argument(owner + ": face " + std::to_string(f) + " of " + std::to_string(F.rows()));
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= V.rows())
        throw std::invalid_argument(owner + ": triangle " + std::to_string(f) + " refers to vertex " +
                                    std::to_string(F(f, k)) + " of " + std::to_string(V.rows()));
  }
  V_ = V;
  F_ = F;
  order_ = faces;
  std::vector<Eigen::Vector3d> centroids(F.rows(), Eigen::Vector3d::Zero());
  for (int f : faces) centroids[f] = (V.row(F(f, 0)) + V.row(F(f, 1)) + V.row(F(f, 2))).transpose() / 3.0;
  nodes_.clear();
  for (const SplitNode& n : median_split(order_, centroids, 4)) {
    Node node;
    node.first = n.count > 0 ? n.first : n.right;
    node.count = n.count;
    nodes_.push_back(node);
  }
  refit_all();
}

void BoxTree::refit_all() {
  // Children come after their parent, so a reverse sweep is bottom-up (and needs no recursion).
  for (int i = static_cast<int>(nodes_.size()) - 1; i >= 0; --i) {
    Node& node = nodes_[i];
    if (node.count > 0) {
      node.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
      node.hi = -node.lo;
      for (int k = node.first; k < node.first + node.count; ++k) grow_box(V_, F_, order_[k], node.lo, node.hi);
    } else {
      node.lo = nodes_[i + 1].lo.cwiseMin(nodes_[node.first].lo);
      node.hi = nodes_[i + 1].hi.cwiseMax(nodes_[node.first].hi);
    }
  }
}

void BoxTree::refit(const Eigen::MatrixX3d& V, const std::string& owner) {
  if (V.rows() != V_.rows())
    throw std::invalid_argument(owner + "::refit: " + std::to_string(V.rows()) + " vertices, the tree was built on " +
                                std::to_string(V_.rows()));
  V_ = V;
  refit_all();
}

}  // namespace geo
