// Bone axes and sensor ray directions (docs/DESIGN.md section 5), the plain geometry under
// meshret's semantic sensors (b, l, phi) and synth/'s surface anchors, which both take their
// axes from bone_axis.
//
// Axis of joint j: from P_j to its axis child (Hips -> Spine, Spine2 -> Neck, Shoulder -> Arm,
// Foot -> ToeBase, otherwise the next joint down its chain). A leaf (Head, the hands, the toe
// bases) continues the parent-to-joint direction u from P_j over its extent: the largest
// projection (v - P_j).u over the rest vertices of its segment (a toe base's is its foot's), or,
// where that segment has no vertex (Mutant's LeftHand is weighted to the forearm), over the
// vertices of its body part.
#pragma once

#include "geometry/character.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace geo {

// The joint whose position ends joint j's axis, or -1 for a leaf.
int bone_axis_child(int j);

// Joint j's axis on the rest character (see above): start = P_j, end = the axis child's rest
// position, or P_j + extent u for a leaf (end = start when the leaf has no extent at all).
void bone_axis(const Character& c, int j, Eigen::Vector3d& start, Eigen::Vector3d& end);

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
