#include "geometry/winding_number.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "geometry/box_tree.h"

namespace geo {

namespace {
constexpr int kLeafSize = 8;  // triangles per leaf at most
// The k-DOP's directions: the axes, the face diagonals and the body diagonals (unnormalised:
// a slab's test is unchanged by scale).
const Eigen::Vector3d kHullDirections[13] = {
    {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, -1, 0}, {1, 0, 1}, {1, 0, -1},
    {0, 1, 1}, {0, 1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {1, -1, -1}};
}  // namespace

namespace {
// A sum of angles atan2(y_i, x_i), each in (-pi, pi], kept as the complex product z of the
// (x_i + i y_i) and a count of whole turns, so that a query's near triangles cost one atan2
// in all instead of one each. Turns: multiplying z (argument a in (-pi, pi]) by w (argument b)
// gives a + b in (-2pi, 2pi]; the product's argument wraps only when both lie in the same half
// plane and the product leaves it (a, b >= 0 and arg(zw) < 0 is a + b > pi; the mirror case is
// a + b <= -pi). The sign bits decide the halves, as atan2 does with a signed zero. z is
// rescaled by exact powers of two so that a long product neither overflows nor underflows.
struct AngleSum {
  double re = 1, im = 0;
  int turns = 0;
  void add(double x, double y) {
    if (x == 0 && y == 0) return;  // atan2(0, 0) = 0: no angle
    const bool upper_z = !std::signbit(im), upper_w = !std::signbit(y);
    const double r = re * x - im * y, i = re * y + im * x;
    if (upper_z && upper_w && std::signbit(i)) ++turns;
    if (!upper_z && !upper_w && !std::signbit(i)) --turns;
    re = r, im = i;
    const double size = std::abs(re) + std::abs(im);
    if (size > 0x1p+400 || size < 0x1p-400) {
      const int e = std::ilogb(size);
      re = std::scalbn(re, -e), im = std::scalbn(im, -e);
    }
  }
  double value() const { return std::atan2(im, re) + 2.0 * M_PI * turns; }
};

// The solid angle as atan2's arguments (Van Oosterom and Strackee): Omega = 2 atan2(y, x).
void solid_angle_halves(const Eigen::Vector3d& A, const Eigen::Vector3d& B, const Eigen::Vector3d& C,
                        const Eigen::Vector3d& q, double& x, double& y) {
  const Eigen::Vector3d a = A - q, b = B - q, c = C - q;
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  y = a.dot(b.cross(c));
  x = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
}
}  // namespace

double solid_angle(const Eigen::Vector3d& A, const Eigen::Vector3d& B, const Eigen::Vector3d& C,
                   const Eigen::Vector3d& q) {
  double x, y;
  solid_angle_halves(A, B, C, q, x, y);
  return 2.0 * std::atan2(y, x);
}

double winding_number(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::Vector3d& q) {
  double s = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    s += solid_angle(V.row(F(f, 0)), V.row(F(f, 1)), V.row(F(f, 2)), q);
  return s / (4.0 * M_PI);
}

Eigen::VectorXd winding_numbers(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::MatrixX3d& Q) {
  Eigen::VectorXd w(Q.rows());
  for (Eigen::Index i = 0; i < Q.rows(); ++i) w[i] = winding_number(V, F, Q.row(i).transpose());
  return w;
}

void WindingNumberTree::build(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, double beta) {
  std::vector<int> all(F.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f) all[f] = static_cast<int>(f);
  build(V, F, all, beta);
}

void WindingNumberTree::build(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const std::vector<int>& faces,
                              double beta) {
  if (!(beta > 0)) throw std::invalid_argument("WindingNumberTree: beta must be positive");
  V_ = V;
  F_ = F;
  beta_ = beta;
  tri_ = faces;
  for (int f : tri_) {
    if (f < 0 || f >= F.rows())
      throw std::invalid_argument("WindingNumberTree: face " + std::to_string(f) + " out of range 0.." +
                                  std::to_string(F.rows() - 1));
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= V.rows())
        throw std::invalid_argument("WindingNumberTree: triangle " + std::to_string(f) + " refers to vertex " +
                                    std::to_string(F(f, k)) + " of " + std::to_string(V.rows()));
  }
  std::vector<Eigen::Vector3d> c(F.rows());
  for (int f : tri_) c[f] = (V.row(F(f, 0)) + V.row(F(f, 1)) + V.row(F(f, 2))).transpose() / 3.0;
  nodes_.clear();
  for (const SplitNode& n : median_split(tri_, c, kLeafSize)) {
    Node node;
    node.first = n.first;
    node.count = n.count;
    node.right = n.right;
    nodes_.push_back(node);
  }
  // Each leaf's distinct corners, in leaf order, so that every node's corners are one range.
  corners_.clear();
  if (!nodes_.empty()) collect_corners(0);
  fit();
}

void WindingNumberTree::collect_corners(int i) {
  Node& node = nodes_[i];
  node.corner_first = static_cast<int>(corners_.size());
  if (node.count > 0) {
    for (int k = node.first; k < node.first + node.count; ++k)
      for (int q = 0; q < 3; ++q) {
        const int v = F_(tri_[k], q);
        if (std::find(corners_.begin() + node.corner_first, corners_.end(), v) == corners_.end()) corners_.push_back(v);
      }
  } else {
    collect_corners(i + 1);
    collect_corners(node.right);
  }
  nodes_[i].corner_end = static_cast<int>(corners_.size());
}

void WindingNumberTree::refit(const Eigen::MatrixX3d& V) {
  if (V.rows() != V_.rows())
    throw std::invalid_argument("WindingNumberTree::refit: " + std::to_string(V.rows()) +
                                " vertices, the tree was built on " + std::to_string(V_.rows()));
  V_ = V;
  fit();
}

// Expansion data per node, bottom-up (children have larger indices than their parent). A leaf
// sums its triangles' moments about its own centre; an inner node combines its two children's
// sums, shifted from each child's centre c to its own centre o with d = c - o (u relative to c):
//   M   = sum an (u + d)^T                      = M_c + N_c d^T
//   C_a = sum an_a (S_c + g d^T + d g^T + d d^T) = C_a,c + m_a d^T + d m_a^T + N_c,a d d^T,
// g the triangle centroid relative to c and m_a = (row a of M_c)^T = sum an_a g. So the
// moments cost O(F), not O(F log F) as summing every node's triangles again would. The radius
// stays exact (a bound from the children's spheres was up to 35 % larger on Ortiz's torso and
// cost 38 % more far-field terms per query): the distance from the centre to each of the
// node's corners, which lie contiguous in corners_.
void WindingNumberTree::fit() {
  const int n = static_cast<int>(nodes_.size());
  area_.assign(size_t(n), 0.0);
  far_.resize(size_t(n));
  Eigen::MatrixX3d P(corners_.size(), 3);
  for (size_t k = 0; k < corners_.size(); ++k) P.row(Eigen::Index(k)) = V_.row(corners_[k]);
  for (int i = n - 1; i >= 0; --i) {
    Node& node = nodes_[i];
    node.N.setZero();
    node.M.setZero();
    for (auto& Ci : node.C) Ci.setZero();
    if (node.count > 0) {
      fit_leaf(i);
    } else {
      const int children[2] = {i + 1, node.right};
      const double area = area_[size_t(children[0])] + area_[size_t(children[1])];
      const Eigen::Vector3d c0 = nodes_[children[0]].center, c1 = nodes_[children[1]].center;
      node.center = area > 0 ? Eigen::Vector3d((area_[size_t(children[0])] * c0 + area_[size_t(children[1])] * c1) / area)
                             : Eigen::Vector3d(0.5 * (c0 + c1));
      area_[size_t(i)] = area;
      for (int child : children) {
        const Node& c = nodes_[child];
        const Eigen::Vector3d d = c.center - node.center;
        node.N += c.N;
        node.M += c.M + c.N * d.transpose();
        const Eigen::Matrix3d dd = d * d.transpose();
        for (int a = 0; a < 3; ++a) {
          const Eigen::Vector3d m = c.M.row(a).transpose();
          node.C[a] += c.C[a] + m * d.transpose() + d * m.transpose() + c.N[a] * dd;
        }
      }
    }
    const auto corners = P.middleRows(node.corner_first, node.corner_end - node.corner_first);
    node.radius = std::sqrt((corners.rowwise() - node.center.transpose()).rowwise().squaredNorm().maxCoeff());
    pack(i);
  }
  for (int k = 0; k < kDirections; ++k) {
    const Eigen::VectorXd along = P * kHullDirections[k];
    hull_lo_[k] = P.rows() ? along.minCoeff() : 0.0;
    hull_hi_[k] = P.rows() ? along.maxCoeff() : 0.0;
  }
}

namespace {
// The six quadratic monomials of x, in the order of Far's coefficients.
std::array<double, 6> monomials(const Eigen::Vector3d& x) {
  return {x[0] * x[0], x[1] * x[1], x[2] * x[2], x[0] * x[1], x[0] * x[2], x[1] * x[2]};
}
// Coefficients of x^T A x over those monomials.
void quadratic_form(const Eigen::Matrix3d& A, double out[6]) {
  out[0] = A(0, 0), out[1] = A(1, 1), out[2] = A(2, 2);
  out[3] = A(0, 1) + A(1, 0), out[4] = A(0, 2) + A(2, 0), out[5] = A(1, 2) + A(2, 1);
}
double dot6(const double a[6], const std::array<double, 6>& m) {
  return a[0] * m[0] + a[1] * m[1] + a[2] * m[2] + a[3] * m[3] + a[4] * m[4] + a[5] * m[5];
}
}  // namespace

void WindingNumberTree::pack(int i) {
  const Node& node = nodes_[i];
  Far& f = far_[size_t(i)];
  f.center = node.center;
  f.N = node.N;
  f.reach2 = beta_ * beta_ * node.radius * node.radius;
  f.trace_M = node.M.trace();
  quadratic_form(node.M, f.M_sym);
  for (int k = 0; k < 3; ++k) {
    quadratic_form(node.C[k], f.C_sym[k]);
    f.L[k] = 2.0 * (node.C[0](0, k) + node.C[1](1, k) + node.C[2](2, k)) + node.C[k].trace();
  }
  f.first = node.first, f.count = node.count, f.right = node.right;
}

// A leaf's sums over its own triangles, about their area-weighted centroid. Each corner is read
// from V_ once. C[a] is symmetric (a sum of second moments), so only its upper triangle is
// summed, and mirrored at the end: this runs for every leaf of every refitted frame.
void WindingNumberTree::fit_leaf(int i) {
  Node& node = nodes_[i];
  Eigen::Vector3d corner[kLeafSize][3], an[kLeafSize], cc[kLeafSize];
  double area = 0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero(), mean = Eigen::Vector3d::Zero();
  for (int k = 0; k < node.count; ++k) {
    const int f = tri_[node.first + k];
    for (int q = 0; q < 3; ++q) corner[k][q] = V_.row(F_(f, q)).transpose();
    const Eigen::Vector3d &a = corner[k][0], &b = corner[k][1], &c = corner[k][2];
    an[k] = 0.5 * (b - a).cross(c - a);
    cc[k] = (a + b + c) / 3.0;
    const double A = an[k].norm();
    area += A;
    center += A * cc[k];
    mean += cc[k];
  }
  node.center = area > 0 ? Eigen::Vector3d(center / area) : Eigen::Vector3d(mean / node.count);
  area_[size_t(i)] = area;
  constexpr int kRow[6] = {0, 0, 0, 1, 1, 2}, kCol[6] = {0, 1, 2, 1, 2, 2};
  double upper[3][6] = {};  // C[a]'s entries (kRow[e], kCol[e])
  for (int k = 0; k < node.count; ++k) {
    node.N += an[k];
    node.M += an[k] * (cc[k] - node.center).transpose();
    // Second moment per area of a triangle about the centre: (sum v v^T + s s^T) / 12 with v
    // the vertices relative to the centre and s their sum.
    const Eigen::Vector3d v0 = corner[k][0] - node.center, v1 = corner[k][1] - node.center,
                          v2 = corner[k][2] - node.center, sum = v0 + v1 + v2;
    for (int e = 0; e < 6; ++e) {
      const int r = kRow[e], c = kCol[e];
      const double S = (v0[r] * v0[c] + v1[r] * v1[c] + v2[r] * v2[c] + sum[r] * sum[c]) / 12.0;
      for (int a = 0; a < 3; ++a) upper[a][e] += an[k][a] * S;
    }
  }
  for (int a = 0; a < 3; ++a)
    for (int e = 0; e < 6; ++e) node.C[a](kRow[e], kCol[e]) = node.C[a](kCol[e], kRow[e]) = upper[a][e];
}

double WindingNumberTree::query(const Eigen::Vector3d& q) const {
  if (far_.empty()) return 0.0;
  double s = 0;     // sum of solid angles, far field
  AngleSum halves;  // the near triangles' halved solid angles
  int stack[128];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const int i = stack[--sp];
    const Far& node = far_[size_t(i)];
    const Eigen::Vector3d x = node.center - q;
    const double d2 = x.squaredNorm();
    if (d2 > node.reach2) {
      // Dipole field g(x) = x / |x|^3, summed over the node's area:
      //   order 0: N . g(x)
      //   order 1: J : M with J = I/|x|^3 - 3 x x^T/|x|^5
      //   order 2: 1/2 sum_ijk (d_j d_k g_i) C_i,jk
      //          = 1/2 [ -3 (2 sum_i (C_i x)_i + sum_i x_i tr C_i) / |x|^5 + 15 sum_i x_i x^T C_i x / |x|^7 ]
      // with 2 sum_i (C_i x)_i + sum_i x_i tr C_i = L . x.
      // One square root and one division: each is slow and the rest waits on them.
      const double inv1 = 1.0 / std::sqrt(d2), inv2 = inv1 * inv1;
      const double inv3 = inv2 * inv1, inv5 = inv3 * inv2, inv7 = inv5 * inv2;
      const std::array<double, 6> m = monomials(x);
      const double cubic = x[0] * dot6(node.C_sym[0], m) + x[1] * dot6(node.C_sym[1], m) + x[2] * dot6(node.C_sym[2], m);
      s += (node.N.dot(x) + node.trace_M) * inv3 - (3.0 * dot6(node.M_sym, m) + 1.5 * node.L.dot(x)) * inv5 +
           7.5 * cubic * inv7;
      continue;
    }
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        const int f = tri_[k];
        double x, y;
        solid_angle_halves(V_.row(F_(f, 0)), V_.row(F_(f, 1)), V_.row(F_(f, 2)), q, x, y);
        halves.add(x, y);
      }
    } else {
      if (sp + 2 > 128) throw std::runtime_error("WindingNumberTree: traversal stack overflow");
      stack[sp++] = node.right;
      stack[sp++] = i + 1;
    }
  }
  return (s + 2.0 * halves.value()) / (4.0 * M_PI);
}

bool WindingNumberTree::inside(const Eigen::Vector3d& q) const {
  for (int k = 0; k < kDirections; ++k) {
    const double along = kHullDirections[k].dot(q);
    if (along < hull_lo_[k] || along > hull_hi_[k]) return false;
  }
  return query(q) > 0.5;
}

Eigen::VectorXd WindingNumberTree::query(const Eigen::MatrixX3d& Q) const {
  Eigen::VectorXd w(Q.rows());
  for (Eigen::Index i = 0; i < Q.rows(); ++i) w[i] = query(Eigen::Vector3d(Q.row(i).transpose()));
  return w;
}

double WindingNumberTree::inside_fraction(const Eigen::MatrixX3d& Q) const {
  if (Q.rows() == 0) return 0.0;
  Eigen::Index inside = 0;
  for (Eigen::Index i = 0; i < Q.rows(); ++i) inside += this->inside(Eigen::Vector3d(Q.row(i).transpose()));
  return static_cast<double>(inside) / static_cast<double>(Q.rows());
}

}  // namespace geo
