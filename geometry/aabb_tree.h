// A bounding-volume hierarchy of axis-aligned boxes over a triangle mesh, for closest-hit ray
// queries ("BVH" is the mocap file here; STYLE.md calls this aabb_tree).
//
// Legend: V vertices, F triangles.
//   V  V x 3 vertices,  F  F x 3 triangles,  labels  F ints in [0, 63]
//
// Queries can be restricted to a subset of the triangles in two ways: by label (a 64-bit mask of
// the labels to consider, e.g. the face_part or face_segment of a Character; every node keeps
// the union of its triangles' labels, so subtrees without a wanted label are skipped), or by an
// explicit per-triangle allow list.
//
// Build: the BoxTree of box_tree.h (median split, leaves of up to 4 triangles), with each node's
// union of labels beside it. refit() updates the boxes after the vertices moved (posed meshes)
// without rebuilding the topology; the labels do not move.
#pragma once

#include "geometry/box_tree.h"
#include "geometry/ray_triangle.h"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <vector>

namespace geo {

class AabbTree {
 public:
  AabbTree() = default;
  AabbTree(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::VectorXi& labels = {}) {
    build(V, F, labels);
  }
  // Throws std::invalid_argument on out-of-range indices or labels.
  void build(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::VectorXi& labels = {});
  // Same F, new vertex positions (same count).
  void refit(const Eigen::MatrixX3d& V);

  static constexpr uint64_t kAllLabels = ~uint64_t{0};

  // Closest hit with tmin < t < tmax among triangles whose label bit is in label_mask.
  RayHit closest_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                     uint64_t label_mask = kAllLabels, double tmin = 0.0,
                     double tmax = std::numeric_limits<double>::infinity()) const;
  // The same among triangles with allowed[f] != 0 (allowed has F entries).
  RayHit closest_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                     const std::vector<uint8_t>& allowed, double tmin = 0.0,
                     double tmax = std::numeric_limits<double>::infinity()) const;

  int face_count() const { return static_cast<int>(tree_.F().rows()); }
  int node_count() const { return static_cast<int>(tree_.nodes().size()); }

 private:
  template <class Allow>
  RayHit query(const Eigen::Vector3d& o, const Eigen::Vector3d& d, uint64_t mask, const Allow& allow, double tmin,
               double tmax) const;

  BoxTree tree_;
  std::vector<uint8_t> label_;         // per face
  std::vector<uint64_t> node_labels_;  // per node: the union of its triangles' label bits
};

// Brute force over every allowed triangle: the simple version the tree is tested against.
RayHit closest_hit_brute_force(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::Vector3d& origin,
                               const Eigen::Vector3d& direction, const std::vector<uint8_t>& allowed = {},
                               double tmin = 0.0, double tmax = std::numeric_limits<double>::infinity());

}  // namespace geo
