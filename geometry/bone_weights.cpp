#include "geometry/bone_weights.h"

#include "geometry/segment_axes.h"
#include "geometry/skeleton.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace geo {

Eigen::MatrixXd bone_distance_weights(const Eigen::MatrixX3d& V0, const Eigen::MatrixX3d& P0,
                                      const BoneWeightOptions& o) {
  if (P0.rows() != kMixamoJoints) throw std::invalid_argument("bone_distance_weights: needs the 22 joints");
  const auto& parents = mixamo_parents();
  // The bones' axes (geometry/segment_axes.h), except that a leaf, having no segment of vertices
  // yet, reaches half its parent bone's length.
  Eigen::MatrixX3d A(kMixamoJoints, 3), B(kMixamoJoints, 3);
  for (int j = 0; j < kMixamoJoints; ++j) {
    A.row(j) = P0.row(j);
    if (const int c = bone_axis_child(j); c >= 0) {
      B.row(j) = P0.row(c);
    } else {
      const Eigen::RowVector3d d = P0.row(j) - P0.row(parents[j]);
      B.row(j) = P0.row(j) + 0.5 * d;
    }
  }
  const double eps = 1e-3 * std::max(P0.col(1).maxCoeff() - P0.col(1).minCoeff(), 1e-9);
  const int k = std::clamp(o.nearest, 1, kMixamoJoints);
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(V0.rows(), kMixamoJoints);
  std::vector<std::pair<double, int>> d(kMixamoJoints);
  for (Eigen::Index v = 0; v < V0.rows(); ++v) {
    const Eigen::RowVector3d p = V0.row(v);
    for (int j = 0; j < kMixamoJoints; ++j) {
      const Eigen::RowVector3d ab = B.row(j) - A.row(j);
      const double len2 = ab.squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - A.row(j)).dot(ab) / len2, 0.0, 1.0) : 0.0;
      d[j] = {(p - (A.row(j) + t * ab)).norm(), j};
    }
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    double s = 0;
    for (int i = 0; i < k; ++i) {
      const double w = 1.0 / std::pow(d[i].first + eps, o.power);
      W(v, d[i].second) = w;
      s += w;
    }
    W.row(v) /= s;
  }
  return W;
}

}  // namespace geo
