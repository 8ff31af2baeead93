#include "geometry/closest_point.h"

#include <algorithm>
#include <stdexcept>
#include <string>


namespace geo {

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c, Eigen::Vector3d& bary) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {  // vertex region a
    bary << 1, 0, 0;
    return a;
  }
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {  // vertex region b
    bary << 0, 1, 0;
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0 && d1 - d3 > 0) {  // edge region ab
    const double v = d1 / (d1 - d3);
    bary << 1 - v, v, 0;
    return a + v * ab;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {  // vertex region c
    bary << 0, 0, 1;
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0 && d2 - d6 > 0) {  // edge region ac
    const double w = d2 / (d2 - d6);
    bary << 1 - w, 0, w;
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0 && (d4 - d3) + (d5 - d6) > 0) {  // edge region bc
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    bary << 0, 1 - w, w;
    return b + w * (c - b);
  }
  const double sum = va + vb + vc;
  if (!(sum > 0)) {
    // A degenerate (zero-area) triangle that no region test claimed (the guards above keep
    // zero-length edges out of the divisions): the nearest point of its three edges.
    const Eigen::Vector3d* corner[3] = {&a, &b, &c};
    Eigen::Vector3d best = a;
    double best_d2 = (p - a).squaredNorm();
    bary << 1, 0, 0;
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d &u = *corner[e], &w = *corner[(e + 1) % 3];
      const double len2 = (w - u).squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - u).dot(w - u) / len2, 0.0, 1.0) : 0.0;
      const Eigen::Vector3d q = u + t * (w - u);
      if ((p - q).squaredNorm() < best_d2) {
        best_d2 = (p - q).squaredNorm();
        best = q;
        bary.setZero();
        bary[e] = 1 - t;
        bary[(e + 1) % 3] = t;
      }
    }
    return best;
  }
  const double v = vb / sum, w = vc / sum;  // face region
  bary << 1 - v - w, v, w;
  return a + v * ab + w * ac;
}

namespace {
double box_squared_distance(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& q) {
  return (lo - q).cwiseMax(q - hi).cwiseMax(0.0).squaredNorm();
}

// Among equally near triangles the lowest row of F wins, so that the answer depends neither on
// the order of the search nor on a hint (a vertex shared by several triangles is exactly as
// near from each of them).
bool nearer(double d2, int face, const ClosestPoint& best) {
  return d2 < best.squared_distance || (d2 == best.squared_distance && face < best.face);
}

ClosestPoint closest_on(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, int f, const Eigen::Vector3d& q) {
  Eigen::Vector3d bary;
  const Eigen::Vector3d p = closest_point_on_triangle(q, V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(),
                                                      V.row(F(f, 2)).transpose(), bary);
  return {f, p, bary, (p - q).squaredNorm()};
}
}  // namespace

void ClosestPointTree::build(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const std::vector<int>& faces) {
  tree_.build(V, F, faces, "ClosestPointTree");
  member_.assign(size_t(F.rows()), 0);
  for (int f : faces) member_[size_t(f)] = 1;
}

ClosestPoint ClosestPointTree::nearest(const Eigen::Vector3d& q, int hint) const {
  const std::vector<BoxTree::Node>& nodes = tree_.nodes();
  const std::vector<int>& order = tree_.order();
  const Eigen::MatrixX3d& V = tree_.V();
  const Eigen::MatrixX3i& F = tree_.F();
  ClosestPoint best;
  if (nodes.empty()) return best;
  if (hint >= 0) {
    if (hint >= int(member_.size()) || !member_[size_t(hint)])
      throw std::invalid_argument("ClosestPointTree::nearest: hint " + std::to_string(hint) +
                                  " is not one of the tree's triangles");
    best = closest_on(V, F, hint, q);
  }
  // A box is skipped only when it is farther than the best by more than rounding can account
  // for: a triangle on a box's face may come out nearer than the box by a few units in the last
  // place of the coordinates (size L), and one as near as the best may be of a lower row. So
  // every triangle the answer could be is compared, and the answer is the lowest row among the
  // least computed distances, whichever way the search went.
  const double L = std::max({q.cwiseAbs().maxCoeff(), nodes[0].lo.cwiseAbs().maxCoeff(), nodes[0].hi.cwiseAbs().maxCoeff()});
  const double absolute_slack = 1e-20 * L * L;
  int stack[128];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const int index = stack[--sp];
    const BoxTree::Node& node = nodes[size_t(index)];
    if (box_squared_distance(node.lo, node.hi, q) > best.squared_distance * (1 + 1e-9) + absolute_slack) continue;
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        const ClosestPoint c = closest_on(V, F, order[size_t(k)], q);
        if (nearer(c.squared_distance, c.face, best)) best = c;
      }
      continue;
    }
    // Descend the nearer child first: push it last.
    const int l = index + 1, r = node.first;
    const double dl = box_squared_distance(nodes[size_t(l)].lo, nodes[size_t(l)].hi, q);
    const double dr = box_squared_distance(nodes[size_t(r)].lo, nodes[size_t(r)].hi, q);
    if (sp + 2 > 128) throw std::runtime_error("ClosestPointTree: traversal stack overflow (degenerate tree)");
    stack[sp++] = dl < dr ? r : l;
    stack[sp++] = dl < dr ? l : r;
  }
  return best;
}

ClosestPoint closest_point_brute_force(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F,
                                       const std::vector<int>& faces, const Eigen::Vector3d& q) {
  ClosestPoint best;
  for (int f : faces) {
    const ClosestPoint c = closest_on(V, F, f, q);
    if (nearer(c.squared_distance, f, best)) best = c;
  }
  return best;
}

}  // namespace geo
