#include "geometry/median_split.h"

#include <algorithm>
#include <limits>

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

}  // namespace geo
