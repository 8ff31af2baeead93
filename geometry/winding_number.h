// Generalised winding number (Jacobson, Kavan and Sorkine-Hornung 2013) for inside tests:
// w(q) = (1/4pi) * sum over triangles of the signed solid angle the triangle subtends at q.
// It is 1 inside and 0 outside a closed, outward-oriented surface, and degrades gracefully on
// the meshes real characters have: holes (w falls smoothly from 1 towards 0 near the hole),
// open boundaries where limbs are cut off, self-intersections and layered clothing (w > 1).
// "Inside" is w > 0.5. Parity voting with rays has no such graceful failure: one ray through a
// hole or a doubled layer flips its answer, and voting only lowers the odds.
//
// Legend: V vertices, F triangles, Q query points.
//   V  V x 3,  F  F x 3 (counter-clockwise seen from outside),  Q  Q x 3
//
// Solid angle of a triangle (a, b, c taken relative to q), Van Oosterom and Strackee 1983:
//   tan(Omega/2) = a.(b x c) / (|a||b||c| + (a.b)|c| + (b.c)|a| + (c.a)|b|)
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace geo {

// Signed solid angle of triangle (a, b, c) seen from q, in (-2pi, 2pi).
double solid_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                   const Eigen::Vector3d& q);

// Exact: the sum over all triangles (O(F) per point). The simple version the tree is tested
// against.
double winding_number(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::Vector3d& q);
Eigen::VectorXd winding_numbers(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::MatrixX3d& Q);

// Fast winding numbers (Barill et al. 2018, "Fast Winding Numbers for Soups and Clouds"): a tree
// over the triangles; a node far from q (distance to its area-weighted centre > beta * its
// radius) is replaced by the Taylor expansion of its dipole field to second order: the
// area-weighted normal sum, the first moments and the second moments of the triangles about the
// node's centre (exact triangle moments, as Barill et al.); near nodes are summed exactly.
// Errors against the exact sum are measured in tests/geometry/test_winding_number.cpp. The
// approximation only acts on far nodes, so it barely shifts the 0.5 level set.
class WindingNumberTree {
 public:
  WindingNumberTree() = default;
  // All triangles of F.
  WindingNumberTree(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, double beta = 2.0) { build(V, F, beta); }
  // Exactly the triangles listed in faces (e.g. the torso segments); an empty list gives a tree
  // whose winding number is 0 everywhere.
  WindingNumberTree(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const std::vector<int>& faces,
                    double beta = 2.0) {
    build(V, F, faces, beta);
  }
  void build(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, double beta = 2.0);
  void build(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const std::vector<int>& faces, double beta = 2.0);
  // Same topology, moved vertices (a posed mesh): recomputes the expansions bottom-up.
  void refit(const Eigen::MatrixX3d& V);

  double query(const Eigen::Vector3d& q) const;
  Eigen::VectorXd query(const Eigen::MatrixX3d& Q) const;
  // w(q) > 0.5, answered without the sum for points outside a 13-direction bounding polytope
  // of the triangles (a k-DOP, as tight as the convex hull up to its 26 planes). Seen from
  // such a point every triangle lies beyond one plane, so the surface covers at most a
  // hemisphere of directions and |w| <= 0.5, unless the surface overlaps itself as seen from
  // there (net coverage above one: layers folded over each other). The test that the two
  // answers agree on posed real characters is in tests/meshret/test_metrics.cpp.
  bool inside(const Eigen::Vector3d& q) const;
  // Share of the points that are inside.
  double inside_fraction(const Eigen::MatrixX3d& Q) const;

  int face_count() const { return static_cast<int>(tri_.size()); }

 private:
  struct Node {
    int first = 0, count = 0;  // leaf range in tri_; count 0: inner, children self+1 and right
    int right = 0;
    Eigen::Vector3d center = Eigen::Vector3d::Zero();  // area-weighted centroid
    double radius = 0;                                 // max distance from center to a vertex
    int corner_first = 0, corner_end = 0;              // its triangles' vertices: a range of corners_
    Eigen::Vector3d N = Eigen::Vector3d::Zero();       // sum of area-weighted normals
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();       // sum of (area n) (centroid - center)^T
    Eigen::Matrix3d C[3] = {Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero()};
    // C[i] = sum of (area n)_i * S_f, S_f the triangle's second moment about center per area
  };
  // What a query needs of a node, packed apart from the moments: the far field as polynomials
  // in x = center - q (the quadratic forms over the monomials x0^2, x1^2, x2^2, x0x1, x0x2, x1x2).
  struct Far {
    Eigen::Vector3d center, N, L;  // L = 2 u + t: u_j = sum_k C_k(k, j), t_k = trace C_k
    double reach2 = 0;             // (beta * radius)^2: farther than this, the expansion is used
    double trace_M = 0;
    double M_sym[6] = {}, C_sym[3][6] = {};  // x^T M x and x^T C_k x as coefficients of the monomials
    int first = 0, count = 0, right = 0;     // as in Node
  };
  void fit();
  void fit_leaf(int i);
  void pack(int i);
  void collect_corners(int i);

  Eigen::MatrixX3d V_;
  Eigen::MatrixX3i F_;
  std::vector<int> tri_;  // faces of F_, leaf order
  std::vector<Node> nodes_;
  std::vector<Far> far_;  // per node, same order
  static constexpr int kDirections = 13;
  double hull_lo_[kDirections] = {}, hull_hi_[kDirections] = {};  // the k-DOP: slabs along kDirections
  std::vector<int> corners_;  // rows of V_: each leaf's distinct triangle corners, leaf order
  std::vector<double> area_;  // per node: total triangle area (scratch of fit)
  double beta_ = 2.0;
};

}  // namespace geo
