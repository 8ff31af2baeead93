#include "geometry/winding_number.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace geo {

double solid_angle(const Eigen::Vector3d& A, const Eigen::Vector3d& B, const Eigen::Vector3d& C,
                   const Eigen::Vector3d& q) {
  const Eigen::Vector3d a = A - q, b = B - q, c = C - q;
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double num = a.dot(b.cross(c));
  const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
  return 2.0 * std::atan2(num, den);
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
  if (!tri_.empty()) build_node(0, static_cast<int>(tri_.size()), c);
  fit();
}

int WindingNumberTree::build_node(int begin, int end, const std::vector<Eigen::Vector3d>& c) {
  const int self = static_cast<int>(nodes_.size());
  nodes_.push_back(Node{});
  if (end - begin <= 8) {
    nodes_[self].first = begin;
    nodes_[self].count = end - begin;
    return self;
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int i = begin; i < end; ++i) {
    lo = lo.cwiseMin(c[tri_[i]]);
    hi = hi.cwiseMax(c[tri_[i]]);
  }
  int axis;
  (hi - lo).maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(tri_.begin() + begin, tri_.begin() + mid, tri_.begin() + end,
                   [&](int a, int b) { return c[a][axis] < c[b][axis]; });
  build_node(begin, mid, c);
  nodes_[self].right = build_node(mid, end, c);
  return self;
}

void WindingNumberTree::refit(const Eigen::MatrixX3d& V) {
  if (V.rows() != V_.rows())
    throw std::invalid_argument("WindingNumberTree::refit: " + std::to_string(V.rows()) +
                                " vertices, the tree was built on " + std::to_string(V_.rows()));
  V_ = V;
  fit();
}

// Expansion data per node, children first (reverse order of nodes_ is bottom-up). For an inner
// node the sums are taken over its leaves' triangles directly, via the leaf ranges it spans,
// so that M is relative to the node's own centre.
void WindingNumberTree::fit() {
  const int n = static_cast<int>(nodes_.size());
  // Range of tri_ under every node: leaves own [first, first+count); inner nodes span their
  // children's ranges, which are contiguous by construction.
  std::vector<int> lo(n), hi(n);
  for (int i = n - 1; i >= 0; --i) {
    if (nodes_[i].count > 0) {
      lo[i] = nodes_[i].first;
      hi[i] = nodes_[i].first + nodes_[i].count;
    } else {
      lo[i] = lo[i + 1];
      hi[i] = hi[nodes_[i].right];
    }
  }
  // Per-triangle area vectors and centroids.
  std::vector<Eigen::Vector3d> an(tri_.size()), cc(tri_.size());
  for (size_t k = 0; k < tri_.size(); ++k) {
    const int f = tri_[k];
    const Eigen::Vector3d a = V_.row(F_(f, 0)), b = V_.row(F_(f, 1)), c = V_.row(F_(f, 2));
    an[k] = 0.5 * (b - a).cross(c - a);
    cc[k] = (a + b + c) / 3.0;
  }
  for (int i = 0; i < n; ++i) {
    Node& node = nodes_[i];
    double area = 0;
    Eigen::Vector3d center = Eigen::Vector3d::Zero(), mean = Eigen::Vector3d::Zero();
    for (int k = lo[i]; k < hi[i]; ++k) {
      const double A = an[k].norm();
      area += A;
      center += A * cc[k];
      mean += cc[k];
    }
    center = area > 0 ? Eigen::Vector3d(center / area) : Eigen::Vector3d(mean / std::max(1, hi[i] - lo[i]));
    node.center = center;
    node.N.setZero();
    node.M.setZero();
    for (auto& Ci : node.C) Ci.setZero();
    double r = 0;
    for (int k = lo[i]; k < hi[i]; ++k) {
      node.N += an[k];
      node.M += an[k] * (cc[k] - center).transpose();
      const int f = tri_[k];
      // Second moment per area of a triangle about the centre: (sum v v^T + s s^T) / 12 with v
      // the vertices relative to the centre and s their sum.
      Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int q = 0; q < 3; ++q) {
        const Eigen::Vector3d v = V_.row(F_(f, q)).transpose() - center;
        S += v * v.transpose();
        sum += v;
        r = std::max(r, v.norm());
      }
      S = (S + sum * sum.transpose()) / 12.0;
      for (int a = 0; a < 3; ++a) node.C[a] += an[k][a] * S;
    }
    node.radius = r;
  }
}

double WindingNumberTree::query(const Eigen::Vector3d& q) const {
  if (nodes_.empty()) return 0.0;
  double s = 0;  // sum of solid angles
  int stack[128];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const int i = stack[--sp];
    const Node& node = nodes_[i];
    const Eigen::Vector3d x = node.center - q;
    const double d2 = x.squaredNorm();
    if (d2 > beta_ * beta_ * node.radius * node.radius) {
      // Dipole field g(x) = x / |x|^3, summed over the node's area:
      //   order 0: N . g(x)
      //   order 1: J : M with J = I/|x|^3 - 3 x x^T/|x|^5
      //   order 2: 1/2 sum_ijk (d_j d_k g_i) C_i,jk
      //          = 1/2 [ -3 (2 sum_i (C_i x)_i + sum_i x_i tr C_i) / |x|^5 + 15 sum_i x_i x^T C_i x / |x|^7 ]
      const double d = std::sqrt(d2), inv3 = 1.0 / (d2 * d), inv5 = inv3 / d2, inv7 = inv5 / d2;
      double a = 0, b = 0, c = 0;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d Cx = node.C[k] * x;
        a += Cx[k];
        b += x[k] * node.C[k].trace();
        c += x[k] * x.dot(Cx);
      }
      s += node.N.dot(x) * inv3 + node.M.trace() * inv3 - 3.0 * x.dot(node.M * x) * inv5 +
           0.5 * (-3.0 * (2.0 * a + b) * inv5 + 15.0 * c * inv7);
      continue;
    }
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        const int f = tri_[k];
        s += solid_angle(V_.row(F_(f, 0)), V_.row(F_(f, 1)), V_.row(F_(f, 2)), q);
      }
    } else {
      if (sp + 2 > 128) throw std::runtime_error("WindingNumberTree: traversal stack overflow");
      stack[sp++] = node.right;
      stack[sp++] = i + 1;
    }
  }
  return s / (4.0 * M_PI);
}

Eigen::VectorXd WindingNumberTree::query(const Eigen::MatrixX3d& Q) const {
  Eigen::VectorXd w(Q.rows());
  for (Eigen::Index i = 0; i < Q.rows(); ++i) w[i] = query(Eigen::Vector3d(Q.row(i).transpose()));
  return w;
}

double WindingNumberTree::inside_fraction(const Eigen::MatrixX3d& Q) const {
  if (Q.rows() == 0) return 0.0;
  Eigen::Index inside = 0;
  for (Eigen::Index i = 0; i < Q.rows(); ++i) inside += query(Eigen::Vector3d(Q.row(i).transpose())) > 0.5;
  return static_cast<double>(inside) / static_cast<double>(Q.rows());
}

}  // namespace geo
