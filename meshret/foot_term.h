#pragma once
// The refinement's foot term: where the source's foot is planted (meshret/feet.h, foot_contacts),
// the target's foot is held still and on the floor; at every frame it is kept out of the floor.
//
// Per frame the target foot's contact point is the lowest of its sampled points (the same choice
// as the metric, which takes the lowest of all foot vertices; the choice is data, remade at every
// evaluation, and the point's position is differentiable). With y the contact point's height,
// floor the target's rest floor, dxz its horizontal displacement from frame t to t + 1, R a
// length (the target's arm radius, as the other terms use), s the speed weight and b the
// below-the-floor weight:
//   feet = sum over planted (foot, t) of (s |dxz|^2 + (y - floor)^2) / (C R^2)
//        + b mean over all (foot, t) of relu(floor - y)^2 / R^2
// C the number of planted entries (the first sum is 0 without any). The first part is the
// metric's skating (squared) and "on the floor"; the second its floor penetration. A slide of
// a few millimetres per frame is as visible as a centimetre of height, hence s; where the two
// planted feet cannot both reach the floor (legs the residuals do not fit), b decides how much
// of the compromise goes below it.
//
// Legend: T frames, J = 22 joints, P sampled foot points (both feet), W influences per point.

#include <array>

#include "autograd/kinematics.h"
#include "geometry/character.h"
#include "meshret/feet.h"
#include "meshret/posing.h"

namespace meshret {

using ag::Tensor;

// The sampled foot points of a character, ready to be skinned: the left foot's first.
template <typename Real>
struct FootPoints : SkinnedPoints<Real> {  // rest_points [P, 3], joints and weights [P, W]
  std::vector<int> vertices;  // P: rows of the character's V
  int left_count = 0;
  double floor_y = 0;         // the character's rest floor
  int size() const { return int(vertices.size()); }
};
// At most points_per_foot per foot, by farthest-point sampling of the foot's vertices (even in
// space, so that heel, toe tip and sole edges are all there: whichever touches first).
template <typename Real>
FootPoints<Real> make_foot_points(const geo::Character& c, int points_per_foot = 64);

// The source's planted frames of one window: per foot, T - 1 flags (foot_contacts).
using FootContacts = std::array<std::vector<uint8_t>, kFeet>;

// The term above for world transforms [T, J, 3, 4]; a scalar, differentiable in the transforms.
template <typename Real>
Tensor<Real> foot_penalty(const FootPoints<Real>& feet, const FootContacts& planted, const Tensor<Real>& transforms,
                          double R, double speed_weight = 1, double below_weight = 1);

// The source's planted frames from its world transforms [T, J, 3, 4] (data, no gradient).
template <typename Real>
FootContacts planted_frames(const geo::Character& source, const Tensor<Real>& transforms, double frame_time,
                            const FootContactOptions& options = {});

}  // namespace meshret
