#include "geometry/aabb_tree.h"

#include <algorithm>
#include <stdexcept>
#include <string>


namespace geo {

void AabbTree::build(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::VectorXi& labels) {
  const Eigen::Index nF = F.rows();
  if (labels.size() != 0 && labels.size() != nF)
    throw std::invalid_argument("AabbTree: " + std::to_string(labels.size()) + " labels for " + std::to_string(nF) +
                                " triangles");
  for (Eigen::Index f = 0; f < labels.size(); ++f)
    if (labels[f] < 0 || labels[f] > 63)
      throw std::invalid_argument("AabbTree: label " + std::to_string(labels[f]) + " of triangle " + std::to_string(f) +
                                  " is outside 0..63");
  std::vector<int> all(static_cast<size_t>(nF));
  for (Eigen::Index f = 0; f < nF; ++f) all[size_t(f)] = static_cast<int>(f);
  tree_.build(V, F, all, "AabbTree");
  label_.assign(nF, 0);
  for (Eigen::Index f = 0; f < labels.size(); ++f) label_[f] = static_cast<uint8_t>(labels[f]);
  // Bottom-up, as the boxes: children come after their parent.
  const std::vector<BoxTree::Node>& nodes = tree_.nodes();
  node_labels_.assign(nodes.size(), 0);
  for (int i = static_cast<int>(nodes.size()) - 1; i >= 0; --i) {
    const BoxTree::Node& node = nodes[size_t(i)];
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k)
        node_labels_[size_t(i)] |= uint64_t{1} << label_[size_t(tree_.order()[size_t(k)])];
    } else {
      node_labels_[size_t(i)] = node_labels_[size_t(i) + 1] | node_labels_[size_t(node.first)];
    }
  }
}

void AabbTree::refit(const Eigen::MatrixX3d& V) { tree_.refit(V, "AabbTree"); }

namespace {
// Slab test; returns the entry distance or +inf when the box is missed within (tmin, tmax).
inline double box_entry(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& o,
                        const Eigen::Vector3d& inv, double tmin, double tmax) {
  double t0 = tmin, t1 = tmax;
  for (int a = 0; a < 3; ++a) {
    double n = (lo[a] - o[a]) * inv[a];
    double f = (hi[a] - o[a]) * inv[a];
    if (n > f) std::swap(n, f);
    // A NaN bound (0 * inf: the origin on a slab plane of a ray parallel to it) must not cull;
    // comparisons with NaN are false, so these keep the previous bound.
    t0 = n > t0 ? n : t0;
    t1 = f < t1 ? f : t1;
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0;
}
}  // namespace

template <class Allow>
RayHit AabbTree::query(const Eigen::Vector3d& o, const Eigen::Vector3d& d, uint64_t mask, const Allow& allow,
                       double tmin, double tmax) const {
  const std::vector<BoxTree::Node>& nodes = tree_.nodes();
  const std::vector<int>& order = tree_.order();
  const Eigen::MatrixX3d& V = tree_.V();
  const Eigen::MatrixX3i& F = tree_.F();
  RayHit best;
  if (nodes.empty() || d.squaredNorm() == 0.0) return best;
  const WatertightRay ray(o, d);
  const Eigen::Vector3d inv(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z());
  // Boxes are grown by a relative epsilon in the slab test so that rays grazing a flat box
  // (all triangles in one plane) still enter it.
  int stack[128];
  int sp = 0;
  stack[sp++] = 0;
  double limit = tmax;
  while (sp > 0) {
    const int index = stack[--sp];
    const BoxTree::Node& node = nodes[size_t(index)];
    if (!(node_labels_[size_t(index)] & mask)) continue;
    const Eigen::Vector3d pad = 1e-9 * (node.hi - node.lo).cwiseAbs() + Eigen::Vector3d::Constant(1e-12);
    if (box_entry(node.lo - pad, node.hi + pad, o, inv, tmin, limit) == std::numeric_limits<double>::infinity())
      continue;
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        const int f = order[size_t(k)];
        if (!((uint64_t{1} << label_[f]) & mask) || !allow(f)) continue;
        double t;
        Eigen::Vector3d b;
        if (ray_triangle(ray, V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(), V.row(F(f, 2)).transpose(),
                         tmin, limit, t, b)) {
          limit = t;
          best.face = f;
          best.t = t;
          best.bary = b;
        }
      }
    } else {
      // Visit the nearer child first: push it last.
      const int l = index + 1, r = node.first;
      const double tl = box_entry(nodes[size_t(l)].lo, nodes[size_t(l)].hi, o, inv, tmin, limit);
      const double tr = box_entry(nodes[size_t(r)].lo, nodes[size_t(r)].hi, o, inv, tmin, limit);
      if (sp + 2 > 128) throw std::runtime_error("AabbTree: traversal stack overflow (degenerate tree)");
      if (tl < tr) {
        stack[sp++] = r;
        stack[sp++] = l;
      } else {
        stack[sp++] = l;
        stack[sp++] = r;
      }
    }
  }
  return best;
}

RayHit AabbTree::closest_hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, uint64_t label_mask, double tmin,
                             double tmax) const {
  return query(o, d, label_mask, [](int) { return true; }, tmin, tmax);
}

RayHit AabbTree::closest_hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const std::vector<uint8_t>& allowed,
                             double tmin, double tmax) const {
  if (static_cast<Eigen::Index>(allowed.size()) != tree_.F().rows())
    throw std::invalid_argument("AabbTree::closest_hit: allow list has " + std::to_string(allowed.size()) +
                                " entries for " + std::to_string(tree_.F().rows()) + " triangles");
  return query(o, d, kAllLabels, [&](int f) { return allowed[f] != 0; }, tmin, tmax);
}

RayHit closest_hit_brute_force(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::Vector3d& o,
                               const Eigen::Vector3d& d, const std::vector<uint8_t>& allowed, double tmin,
                               double tmax) {
  RayHit best;
  const WatertightRay ray(o, d);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    if (!allowed.empty() && !allowed[f]) continue;
    double t;
    Eigen::Vector3d b;
    if (ray_triangle(ray, V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(), V.row(F(f, 2)).transpose(), tmin,
                     best.t < tmax ? best.t : tmax, t, b)) {
      best.face = static_cast<int>(f);
      best.t = t;
      best.bary = b;
    }
  }
  return best;
}

}  // namespace geo
