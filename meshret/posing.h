#pragma once
// The differentiable twins of geometry/'s rotations, forward kinematics and skinning, on
// autograd tensors, so that losses on posed sensors flow back into predicted rotations.
// tests/meshret/test_posing.cpp checks each against the plain geometry/ version.
//
// Legend: [..] leading axes N (batch x frames), J = 22 joints, S sensors, K influences.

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
template <typename T>
Tensor<T> rot6d_to_matrix(const Tensor<T>& r6);
// [.., 3, 3] -> [.., 6]: the first two columns.
template <typename T>
Tensor<T> matrix_to_rot6d(const Tensor<T>& R);
// Quaternions (w, x, y, z) [.., 4] -> [.., 3, 3] (not differentiable: data only).
template <typename T>
Tensor<T> quaternions_to_matrices(const Eigen::MatrixX4d& Q, const std::vector<int64_t>& leading_dims);

// A plain matrix as a [rows, cols] tensor (data, no graph).
template <typename T>
Tensor<T> tensor_of(const Eigen::MatrixXd& m);

// Mesh vertices ready for differentiable skinning (ag::skin): their rest positions and every
// nonzero influence, padded with zero weights to the most any of them has (K).
template <typename T>
struct SkinnedPoints {
  Tensor<T> rest_points;  // [P, 3]
  Tensor<T> rest_joints;  // [J, 3] rest world joint positions
  ag::Index joints;       // [P, K] influence joints
  Tensor<T> weights;      // [P, K] influence weights (zero where padded)
};
template <typename T>
SkinnedPoints<T> skinned_points(const geo::Character& c, const std::vector<int>& vertices);

// What a character's skeleton and sensors need for differentiable posing, as tensors.
template <typename T>
struct Rig {
  std::vector<int> parents;     // J
  Tensor<T> offsets;            // [J, 3] rest offsets (the root's unused: root positions are absolute)
  Tensor<T> rest_joints;        // [J, 3] rest world joint positions
  Tensor<T> sensor_points;      // [S, 3] rest sensor locations (zeros where invalid)
  Tensor<T> sensor_axes;        // [3S, 3] rest frame columns t1, t2, n of every sensor, as directions
  ag::Index joints, joints3;    // [S, K] and [3S, K] influence joints
  Tensor<T> weights, weights3;  // [S, K] and [3S, K] influence weights
  std::vector<uint8_t> valid;   // S
  std::vector<int> sensor_bones;  // S: the joint each sensor rides on
  double arm_radius = 0;          // SensorSet::arm_radius, the length the contact terms measure in
};
template <typename T>
Rig<T> make_rig(const geo::Character& c, const SensorSet& sensors);

// World transforms [.., J, 3, 4] (rotation | position) from local rotations [.., J, 3, 3] and root
// positions [.., 3] on the rig's skeleton.
template <typename T>
Tensor<T> pose_skeleton(const Rig<T>& rig, const Tensor<T>& local, const Tensor<T>& root);

// Sensors posed by world transforms [.., J, 3, 4]: locations [.., S, 3] and frames [.., S, 3, 3]
// (columns t1, t2, n); locations move as points, frame columns as directions.
template <typename T>
struct PosedSensors {
  Tensor<T> p, t;
};
template <typename T>
PosedSensors<T> pose_sensors(const Rig<T>& rig, const Tensor<T>& transforms);

// The world rotations [.., E, 3, 3] of the end effectors (Head, LeftHand, RightHand,
// LeftToeBase, RightToeBase) from world transforms [.., J, 3, 4].
const std::vector<int64_t>& end_effector_joints();
template <typename T>
Tensor<T> end_effector_rotations(const Tensor<T>& transforms);
// The world rotations [.., E, 3, 3] of the given joints from world transforms [.., J, 3, 4].
template <typename T>
Tensor<T> joint_rotations(const Tensor<T>& transforms, const std::vector<int64_t>& joints);

}  // namespace meshret
