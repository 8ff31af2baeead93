// The refinement's foot term (see foot_term.h).
#include "meshret/foot_term.h"

#include <limits>

#include "meshret/penetration.h"
#include "meshret/posing.h"

namespace meshret {

template <typename Real>
FootPoints<Real> make_foot_points(const geo::Character& c, int points_per_foot) {
  AG_CHECK(points_per_foot > 0, "make_foot_points: points_per_foot is ", points_per_foot);
  FootPoints<Real> out;
  out.floor_y = c.floor_y;
  for (int f = 0; f < kFeet; ++f) {
    const std::vector<int> foot = foot_vertices(c, f);
    AG_CHECK(!foot.empty(), "make_foot_points: character ", c.name, " has no vertex on its ",
             f == 0 ? "left" : "right", " foot");
    // Seeded at the ankle, so the first point taken is the one farthest from it (a toe tip).
    const Eigen::Vector3d ankle = c.rest_joints.row(f == 0 ? geo::LeftFoot : geo::RightFoot).transpose();
    const std::vector<int> taken = farthest_point_sample(c.V, foot, points_per_foot, ankle);
    out.vertices.insert(out.vertices.end(), taken.begin(), taken.end());
    if (f == 0) out.left_count = int(taken.size());
  }
  static_cast<SkinnedPoints<Real>&>(out) = skinned_points<Real>(c, out.vertices);
  return out;
}

template <typename Real>
Tensor<Real> foot_penalty(const FootPoints<Real>& feet, const FootContacts& planted, const Tensor<Real>& transforms,
                          double R, double speed_weight, double below_weight) {
  AG_CHECK(R > 0, "foot_penalty: the length R is ", R, ", expected > 0");
  AG_CHECK(transforms.rank() == 4 && transforms.dim(1) == kJoints, "foot_penalty: transforms of shape ", transforms.shape(),
           " (expected [T, 22, 3, 4])");
  const int64_t frames = transforms.dim(0), P = feet.size();
  for (int f = 0; f < kFeet; ++f)
    AG_CHECK(int64_t(planted[f].size()) == std::max<int64_t>(0, frames - 1), "foot_penalty: ", planted[f].size(),
             " planted flags for ", frames, " frames (expected one per frame but the last)");
  const Tensor<Real> v = ag::skin(transforms, feet.rest_points, feet.rest_joints, feet.joints, feet.weights, false);
  const Tensor<Real> flat = ag::reshape(v, {frames * P, 3});
  // Per frame and foot, the lowest point (data): its row now, and the same point's next frame.
  const Real* y = v.data();
  std::vector<int64_t> lowest, at, next;
  for (int64_t t = 0; t < frames; ++t)
    for (int f = 0; f < kFeet; ++f) {
      const int64_t begin = f == 0 ? 0 : feet.left_count, end = f == 0 ? feet.left_count : P;
      int64_t low = begin;
      for (int64_t i = begin; i < end; ++i)
        if (y[(t * P + i) * 3 + 1] < y[(t * P + low) * 3 + 1]) low = i;
      lowest.push_back(t * P + low);
      if (t + 1 < frames && planted[f][size_t(t)]) at.push_back(t * P + low), next.push_back((t + 1) * P + low);
    }
  const Real floor = Real(feet.floor_y), inv_r2 = Real(1 / (R * R));
  const Tensor<Real> low_y = ag::slice(ag::index_select(flat, 0, ag::Index(lowest)), 1, 1, 2);
  const Tensor<Real> below = ag::relu(ag::add_scalar(ag::neg(low_y), floor));
  Tensor<Real> out = ag::mul_scalar(ag::mean(ag::mul(below, below)), inv_r2 * Real(below_weight));
  if (at.empty()) return out;
  const Tensor<Real> a = ag::index_select(flat, 0, ag::Index(at));
  const Tensor<Real> dxz =
      ag::index_select(ag::sub(ag::index_select(flat, 0, ag::Index(next)), a), 1, ag::Index({0, 2}));
  const Tensor<Real> above = ag::add_scalar(ag::slice(a, 1, 1, 2), -floor);
  const Tensor<Real> planted_sum =
      ag::add(ag::mul_scalar(ag::sum(ag::mul(dxz, dxz)), Real(speed_weight)), ag::sum(ag::mul(above, above)));
  return ag::add(out, ag::mul_scalar(planted_sum, inv_r2 / Real(at.size())));
}

template <typename Real>
FootContacts planted_frames(const geo::Character& source, const Tensor<Real>& transforms, double frame_time,
                            const FootContactOptions& options) {
  AG_CHECK(transforms.rank() == 4 && transforms.dim(1) == kJoints && transforms.dim(2) == 3 && transforms.dim(3) == 4,
           "planted_frames: transforms of shape ", transforms.shape(), " (expected [T, 22, 3, 4])");
  const int64_t n = transforms.dim(0) * kJoints;
  geo::Matrix3dList R(static_cast<size_t>(n));
  Eigen::MatrixX3d P(n, 3);
  const Real* G = transforms.data();
  for (int64_t i = 0; i < n; ++i)
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R[size_t(i)](r, c) = double(G[i * 12 + r * 4 + c]);
      P(i, r) = double(G[i * 12 + r * 4 + 3]);
    }
  return foot_contacts(foot_track(source, R, P, frame_time), options);
}

#define MESHRET_INSTANTIATE(Real)                                                                               \
  template FootPoints<Real> make_foot_points<Real>(const geo::Character&, int);                                 \
  template Tensor<Real> foot_penalty(const FootPoints<Real>&, const FootContacts&, const Tensor<Real>&, double, \
                                     double, double);                                                           \
  template FootContacts planted_frames(const geo::Character&, const Tensor<Real>&, double, const FootContactOptions&);
MESHRET_INSTANTIATE(float)
MESHRET_INSTANTIATE(double)

}  // namespace meshret
