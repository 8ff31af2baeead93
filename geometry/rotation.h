// Rotations: quaternions, matrices, Euler angles (all six orders, intrinsic or extrinsic),
// axis-angle, slerp and the 6-D representation; whether a 4x4 transform inverts. Plain double Eigen types.
//
// Conventions
//   Quaternions are Eigen::Quaterniond; where they are stored in arrays the row is (w, x, y, z).
//   Matrices act on column vectors: v_world = R * v_local.
//   Angles are in radians (the BVH reader converts degrees).
//   Euler order "XYZ", intrinsic:  R = Rx(a0) * Ry(a1) * Rz(a2)   (what BVH channel lists mean)
//   Euler order "XYZ", extrinsic:  R = Rz(a2) * Ry(a1) * Rx(a0)   (rotate about fixed X, then Y, then Z)
//   6-D: the first two columns of R stacked, (r00 r10 r20 r01 r11 r21); back by Gram-Schmidt.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <optional>
#include <string>

namespace geo {

enum class Axis { X = 0, Y = 1, Z = 2 };

// The three axes of an Euler angle sequence, in the order they are listed (a0, a1, a2).
struct EulerOrder {
  std::array<Axis, 3> axes{Axis::X, Axis::Y, Axis::Z};
  bool extrinsic = false;  // false: intrinsic (BVH), true: extrinsic (fixed axes)
};

// All six Tait-Bryan orders, for tests and loops.
std::array<std::array<Axis, 3>, 6> all_euler_axis_orders();

// "XYZ", "zyx", ... -> axes; returns false (and leaves out unchanged) on anything else,
// including repeated axes.
bool parse_euler_axes(const std::string& text, std::array<Axis, 3>& out);
std::string euler_axes_name(const std::array<Axis, 3>& axes);

// Elementary rotation by angle (radians) about one axis.
Eigen::Matrix3d axis_rotation(Axis axis, double angle);

// angles (a0, a1, a2) in radians -> R
Eigen::Matrix3d euler_to_matrix(const Eigen::Vector3d& angles, const EulerOrder& order);
// R -> angles (a0, a1, a2), with a1 in [-pi/2, pi/2] and a0, a2 in (-pi, pi]; at gimbal lock
// (|cos a1| ~ 0) a2 is set to 0 and a0 carries the whole remaining rotation.
Eigen::Vector3d matrix_to_euler(const Eigen::Matrix3d& R, const EulerOrder& order);

// Quaternion <-> matrix. matrix_to_quat uses Shepperd's branch on the largest diagonal term, so
// it is stable near 180 degrees; the result has w >= 0.
Eigen::Matrix3d quat_to_matrix(const Eigen::Quaterniond& q);
Eigen::Quaterniond matrix_to_quat(const Eigen::Matrix3d& R);

// Axis-angle as a 3-vector: direction = axis, norm = angle in radians (Rodrigues vector).
Eigen::Matrix3d axis_angle_to_matrix(const Eigen::Vector3d& aa);
Eigen::Quaterniond axis_angle_to_quat(const Eigen::Vector3d& aa);
// Angle in [0, pi]; near pi the axis comes from the quaternion's vector part, which stays well
// conditioned (no division by sin(angle)).
Eigen::Vector3d quat_to_axis_angle(const Eigen::Quaterniond& q);
Eigen::Vector3d matrix_to_axis_angle(const Eigen::Matrix3d& R);

// Spherical linear interpolation along the shorter arc; t in [0, 1]. Falls back to normalised
// linear interpolation when the quaternions are within 1e-6 rad of each other.
Eigen::Quaterniond slerp(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1, double t);

// 6-D representation (Zhou et al. 2019): first two columns of R.
Eigen::Matrix<double, 6, 1> matrix_to_rot6d(const Eigen::Matrix3d& R);
// Gram-Schmidt: b1 = a1/|a1|, b2 = (a2 - (b1.a2) b1)/|..|, b3 = b1 x b2, R = [b1 b2 b3].
// Degenerate input (a1 ~ 0 or a2 parallel to a1) is completed with an arbitrary orthonormal
// frame instead of producing NaN.
Eigen::Matrix3d rot6d_to_matrix(const Eigen::Matrix<double, 6, 1>& r);

// Quaternion stored as a row (w, x, y, z) <-> Eigen.
inline Eigen::Quaterniond quat_from_row(const Eigen::Vector4d& wxyz) {
  return Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
}
inline Eigen::Vector4d quat_to_row(const Eigen::Quaterniond& q) {
  return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
}

// Angle in radians between two rotations (0 .. pi).
double rotation_angle_between(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B);

// The inverse of a 4x4 transform read from a file (a bind or offset matrix), or nothing when it
// cannot be inverted safely: the entries and the inverse must be finite, and the 3x3 part's
// smallest singular value at least 1e-9 of its largest. That test is free of scale: a determinant
// threshold (the cube of the scale) would refuse a sound bind in millimetres and pass one
// flattened along a single axis.
std::optional<Eigen::Matrix4d> safe_inverse(const Eigen::Matrix4d& M);

}  // namespace geo
