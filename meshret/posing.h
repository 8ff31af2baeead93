#pragma once
// The differentiable twins of geometry/'s rotations, forward kinematics and skinning, on
// autograd tensors, so that losses on posed sensors flow back into predicted rotations.
// tests/meshret/test_posing.cpp checks each against the plain geometry/ version.
//
// Legend: [..] leading axes N (batch x frames), J = 22 joints, S sensors, W influences per point.

#include <vector>

#include "autograd/kinematics.h"
#include "geometry/character.h"
#include "meshret/sensors.h"

namespace meshret {

using ag::Tensor;

// The joints of every pose tensor ([.., J, 6], [.., J, 3, 4]): geometry's one joint count.
constexpr int kJoints = geo::kMixamoJoints;

// 6-D rotations [.., 6] (first two columns of R, column-major: a1 then a2) -> [.., 3, 3]:
// b1 = a1 / |a1|, b2 = normalise(a2 - (b1.a2) b1), b3 = b1 x b2, R = [b1 b2 b3].
template <typename Real>
Tensor<Real> rot6d_to_matrix(const Tensor<Real>& r6);
// [.., 3, 3] -> [.., 6]: the first two columns.
template <typename Real>
Tensor<Real> matrix_to_rot6d(const Tensor<Real>& R);
// Quaternions (w, x, y, z) [.., 4] -> [.., 3, 3] (not differentiable: data only).
template <typename Real>
Tensor<Real> quaternions_to_matrices(const Eigen::MatrixX4d& Q, const std::vector<int64_t>& leading_dims);

// A plain matrix as a [rows, cols] tensor (data, no graph).
template <typename Real>
Tensor<Real> tensor_of(const Eigen::MatrixXd& m);

// Mesh vertices ready for differentiable skinning (ag::skin): their rest positions and every
// nonzero influence, padded with zero weights to the most any of them has (W).
template <typename Real>
struct SkinnedPoints {
  Tensor<Real> rest_points;  // [P, 3]
  Tensor<Real> rest_joints;  // [J, 3] rest world joint positions
  ag::Index joints;       // [P, W] influence joints
  Tensor<Real> weights;   // [P, W] influence weights (zero where padded)
};
template <typename Real>
SkinnedPoints<Real> skinned_points(const geo::Character& c, const std::vector<int>& vertices);

// What a character's skeleton and sensors need for differentiable posing, as tensors.
template <typename Real>
struct Rig {
  std::vector<int> parents;     // J
  Tensor<Real> offsets;         // [J, 3] rest offsets (the root's unused: root positions are absolute)
  Tensor<Real> rest_joints;     // [J, 3] rest world joint positions
  Tensor<Real> sensor_points;   // [S, 3] rest sensor locations (zeros where invalid)
  Tensor<Real> sensor_axes;     // [3S, 3] rest frame columns t1, t2, n of every sensor, as directions
  ag::Index joints, joints3;    // [S, W] and [3S, W] influence joints
  Tensor<Real> weights, weights3;  // [S, W] and [3S, W] influence weights
  std::vector<uint8_t> valid;   // S
  std::vector<int> sensor_bones;  // S: the joint each sensor rides on
  double arm_radius = 0;          // SensorSet::arm_radius, the length the contact terms measure in
};
template <typename Real>
Rig<Real> make_rig(const geo::Character& c, const SensorSet& sensors);

// World transforms [.., J, 3, 4] (rotation | position) from local rotations [.., J, 3, 3] and root
// positions [.., 3] on the rig's skeleton.
template <typename Real>
Tensor<Real> pose_skeleton(const Rig<Real>& rig, const Tensor<Real>& local, const Tensor<Real>& root);

// Sensors posed by world transforms [.., J, 3, 4]: locations [.., S, 3] and frames [.., S, 3, 3]
// (columns t1, t2, n); locations move as points, frame columns as directions.
template <typename Real>
struct PosedSensors {
  Tensor<Real> p, t;
};
template <typename Real>
PosedSensors<Real> pose_sensors(const Rig<Real>& rig, const Tensor<Real>& transforms);

// The world rotations [.., E, 3, 3] of the end effectors (Head, LeftHand, RightHand,
// LeftToeBase, RightToeBase) from world transforms [.., J, 3, 4].
const std::vector<int64_t>& end_effector_joints();
template <typename Real>
Tensor<Real> end_effector_rotations(const Tensor<Real>& transforms);
// The world rotations [.., E, 3, 3] of the given joints from world transforms [.., J, 3, 4].
template <typename Real>
Tensor<Real> joint_rotations(const Tensor<Real>& transforms, const std::vector<int64_t>& joints);

}  // namespace meshret
