// Closest points on triangle meshes: for a query point, the nearest point of a set of triangles,
// with its triangle and barycentric coordinates (so that a normal can be interpolated there).
// The penetration term of meshret/penetration.h asks this of the posed torso and head for every
// arm query point and frame; the tree makes that a few microseconds per query.
//
// Legend: V vertices, F triangles.
//   V  V x 3 vertices,  F  F x 3 triangles,  faces  a subset of F's rows (indices)
//
// Tree: the BoxTree of box_tree.h (as aabb_tree.h); a query descends the nearer child first and
// skips every box farther than the best distance so far (by more than rounding). refit() moves
// the boxes with the vertices (a posed mesh) without rebuilding: answers stay exact, only the
// pruning loosens when the pose is far from the one the tree was built on. The answer does not
// depend on the tree's shape, the order of the search or a hint: it is the lowest row of F among
// the triangles at the least computed distance, as the brute force gives it.
#pragma once

#include "geometry/box_tree.h"

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

namespace geo {

struct ClosestPoint {
  int face = -1;  // row of F; -1 when there is no triangle
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d bary = Eigen::Vector3d::Zero();  // point = bary[0] v0 + bary[1] v1 + bary[2] v2
  double squared_distance = std::numeric_limits<double>::infinity();
  bool found() const { return face >= 0; }
};

// The point of triangle (a, b, c) nearest to p, by the Voronoi regions of its vertices, edges and
// face (Ericson, "Real-Time Collision Detection", 2005, section 5.1.5); bary receives its
// barycentric coordinates. A degenerate triangle gives the nearest point of its edges.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c, Eigen::Vector3d& bary);

class ClosestPointTree {
 public:
  ClosestPointTree() = default;
  // Exactly the triangles listed in faces (rows of F). Throws std::invalid_argument on an index
  // out of range.
  ClosestPointTree(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const std::vector<int>& faces) {
    build(V, F, faces);
  }
  void build(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const std::vector<int>& faces);
  // Same triangles, moved vertices (same count).
  void refit(const Eigen::MatrixX3d& V) { tree_.refit(V, "ClosestPointTree"); }

  // The nearest point of the tree's triangles; among equally near ones, that of the lowest row of
  // F. `hint`, a triangle of the tree likely to be near (last frame's or last step's answer),
  // only speeds the search up: its distance bounds it from the start. The answer is the same
  // with any hint or none. Throws std::invalid_argument on a hint that is not in the tree.
  ClosestPoint nearest(const Eigen::Vector3d& q, int hint = -1) const;
  int face_count() const { return static_cast<int>(tree_.order().size()); }

 private:
  BoxTree tree_;
  std::vector<uint8_t> member_;  // per row of F: 1 when the tree holds that triangle
};

// Every listed triangle in turn, the same tie rule: the simple version the tree is tested against.
ClosestPoint closest_point_brute_force(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F,
                                       const std::vector<int>& faces, const Eigen::Vector3d& q);

}  // namespace geo
