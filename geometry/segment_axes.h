// Bone-segment axes and sensor ray directions (docs/DESIGN.md section 5), the plain geometry under
// meshret's semantic sensors (b, l, phi).
//
// Legend: J = 22 joints.   P  J x 3 joint positions (rest or posed)
//
// Axis of joint j's segment: from P_j to its child joint (Spine2 -> Neck, Hips -> Spine,
// Foot -> ToeBase, Shoulder -> Arm, ...). For a leaf (Head, the hands, the toe bases) the axis
// continues the parent-to-joint direction u from P_j over the leaf extent e_j: the largest
// projection (v - P_j).u over the segment's rest vertices (0 when it has none, e.g. Mutant's
// LeftHand; then the axis is degenerate and sensors on it are invalid).
#pragma once

#include "geometry/character.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace geo {

// J extents (0 for joints that are not leaves). Leaf vertices: vertex_segment == j for Head and
// the hands; vertex_joint == j for the toe bases (whose weight joins the foot segment).
Eigen::VectorXd leaf_extents(const Character& c);

// Axis start and end points (J x 3 each) for joint positions P (rest or posed) and extents.
void segment_axes(const Eigen::MatrixX3d& P, const Eigen::VectorXd& extents, Eigen::MatrixX3d& start,
                  Eigen::MatrixX3d& end);

// The character's facing direction: cross(across, up) with across = (LeftArm - RightArm) +
// (LeftUpLeg - RightUpLeg) made orthogonal to up, as R2ET estimates heading (+Z for a Mixamo
// T-pose with Y up).
Eigen::Vector3d facing_direction(const Eigen::MatrixX3d& P, const Eigen::Vector3d& up = Eigen::Vector3d::UnitY());

// Sensor ray direction for angle phi around a bone: cos(phi) f + sin(phi) (f x b), with b the
// unit bone direction and f the forward direction made orthogonal to b by Gram-Schmidt; where
// |cos(forward, b)| > parallel_cos (0.95 in docs/DESIGN.md) the up axis replaces forward.
Eigen::Vector3d sensor_ray_direction(const Eigen::Vector3d& bone, const Eigen::Vector3d& forward, double phi,
                                     const Eigen::Vector3d& up = Eigen::Vector3d::UnitY(),
                                     double parallel_cos = 0.95);

}  // namespace geo
