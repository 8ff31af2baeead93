#include "meshret/posing.h"

#include <Eigen/Geometry>

#include "geometry/skeleton.h"

namespace meshret {

template <typename Real>
Tensor<Real> rot6d_to_matrix(const Tensor<Real>& r6) {
  AG_CHECK(r6.rank() >= 1 && r6.dim(-1) == 6, "rot6d_to_matrix: input of shape ", r6.shape(), ", expected [.., 6]");
  const Tensor<Real> a1 = ag::slice(r6, -1, 0, 3), a2 = ag::slice(r6, -1, 3, 6);
  const Tensor<Real> b1 = ag::normalize(a1, -1);
  const Tensor<Real> b2 = ag::normalize(ag::sub(a2, ag::mul(ag::sum(ag::mul(b1, a2), -1, true), b1)), -1);
  const Tensor<Real> b3 = ag::cross(b1, b2, -1);
  return ag::stack<Real>({b1, b2, b3}, -1);  // out[.., r, c] = b_c[r]
}

template <typename Real>
Tensor<Real> matrix_to_rot6d(const Tensor<Real>& R) {
  AG_CHECK(R.rank() >= 2 && R.dim(-1) == 3 && R.dim(-2) == 3, "matrix_to_rot6d: input of shape ", R.shape(),
           ", expected [.., 3, 3]");
  std::vector<int64_t> dims = R.shape().dims();
  dims.pop_back();
  dims.back() = 6;
  return ag::reshape(ag::transpose(ag::slice(R, -1, 0, 2)), dims);  // rows of R^T are the columns of R
}

template <typename Real>
Tensor<Real> quaternions_to_matrices(const Eigen::MatrixX4d& Q, const std::vector<int64_t>& leading_dims) {
  std::vector<int64_t> dims = leading_dims;
  dims.push_back(3);
  dims.push_back(3);
  Tensor<Real> out = Tensor<Real>::empty(ag::Shape(dims));
  AG_CHECK(out.numel() == Q.rows() * 9, "quaternions_to_matrices: ", Q.rows(), " quaternions for shape ", out.shape());
  for (int64_t i = 0; i < Q.rows(); ++i) {
    const Eigen::Matrix3d R = Eigen::Quaterniond(Q(i, 0), Q(i, 1), Q(i, 2), Q(i, 3)).normalized().toRotationMatrix();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out.data()[i * 9 + r * 3 + c] = Real(R(r, c));
  }
  return out;
}

template <typename Real>
Tensor<Real> tensor_of(const Eigen::MatrixXd& m) {
  Tensor<Real> t = Tensor<Real>::empty({m.rows(), m.cols()});
  for (int64_t r = 0; r < m.rows(); ++r)
    for (int64_t c = 0; c < m.cols(); ++c) t.data()[r * m.cols() + c] = Real(m(r, c));
  return t;
}
template Tensor<float> tensor_of(const Eigen::MatrixXd&);
template Tensor<double> tensor_of(const Eigen::MatrixXd&);

template <typename Real>
Rig<Real> make_rig(const geo::Character& c, const SensorSet& s) {
  Rig<Real> rig;
  rig.parents = c.skeleton.parents;
  rig.offsets = tensor_of<Real>(c.skeleton.offsets);
  rig.rest_joints = tensor_of<Real>(c.rest_joints);
  rig.valid = s.valid;
  rig.arm_radius = s.arm_radius;
  for (const SensorCoord& c : s.coords) rig.sensor_bones.push_back(c.bone);
  const int64_t S = s.size(), J = c.W.cols();
  // An invalid sensor is carried rigidly by its bone at its ray origin with an identity frame, so
  // that it has a well-defined (masked) value on every character and its frame stays invertible.
  Eigen::MatrixX3d points = s.position;
  Eigen::MatrixXd weights = s.weights;
  std::vector<Eigen::Matrix3d> frames = s.frame;
  for (int64_t i = 0; i < S; ++i)
    if (!s.valid[i]) {
      points.row(i) = s.origin.row(i);
      weights.row(i).setZero();
      weights(i, s.coords[i].bone) = 1;
      frames[i].setIdentity();
    }
  rig.sensor_points = tensor_of<Real>(points);
  Eigen::MatrixXd axes(3 * S, 3);
  for (int64_t i = 0; i < S; ++i)
    for (int k = 0; k < 3; ++k) axes.row(3 * i + k) = frames[i].col(k).transpose();
  rig.sensor_axes = tensor_of<Real>(axes);
  // Influences: every joint with a nonzero interpolated weight, padded with zero weights.
  int64_t W = 1;
  for (int64_t i = 0; i < S; ++i) W = std::max<int64_t>(W, (weights.row(i).array() > 0).count());
  std::vector<int64_t> idx(S * W, 0), idx3(3 * S * W, 0);
  std::vector<Real> w(S * W, Real(0)), w3(3 * S * W, Real(0));
  for (int64_t i = 0; i < S; ++i) {
    int64_t k = 0;
    for (int64_t j = 0; j < J; ++j)
      if (weights(i, j) > 0) idx[i * W + k] = j, w[i * W + k] = Real(weights(i, j)), ++k;
    for (int a = 0; a < 3; ++a)
      for (int64_t q = 0; q < W; ++q)
        idx3[(3 * i + a) * W + q] = idx[i * W + q], w3[(3 * i + a) * W + q] = w[i * W + q];
  }
  rig.joints = ag::Index(ag::Shape{S, W}, idx);
  rig.joints3 = ag::Index(ag::Shape{3 * S, W}, idx3);
  rig.weights = Tensor<Real>::from_values({S, W}, w);
  rig.weights3 = Tensor<Real>::from_values({3 * S, W}, w3);
  return rig;
}

template <typename Real>
Tensor<Real> pose_skeleton(const Rig<Real>& rig, const Tensor<Real>& local, const Tensor<Real>& root) {
  return ag::forward_kinematics(local, rig.offsets, root, rig.parents);
}

template <typename Real>
PosedSensors<Real> pose_sensors(const Rig<Real>& rig, const Tensor<Real>& transforms) {
  PosedSensors<Real> out;
  out.p = ag::skin(transforms, rig.sensor_points, rig.rest_joints, rig.joints, rig.weights, false);
  const Tensor<Real> axes = ag::skin(transforms, rig.sensor_axes, rig.rest_joints, rig.joints3, rig.weights3, true);
  std::vector<int64_t> dims = axes.shape().dims();  // [.., 3S, 3]
  dims[dims.size() - 2] /= 3;
  dims.insert(dims.end() - 1, 3);  // [.., S, 3 (column), 3 (xyz)]
  out.t = ag::transpose(ag::reshape(axes, dims));
  return out;
}

const std::vector<int64_t>& end_effector_joints() {
  static const std::vector<int64_t> joints{geo::Head, geo::LeftHand, geo::RightHand, geo::LeftToeBase,
                                           geo::RightToeBase};
  return joints;
}

template <typename Real>
Tensor<Real> joint_rotations(const Tensor<Real>& transforms, const std::vector<int64_t>& joints) {
  return ag::slice(ag::index_select(transforms, -3, ag::Index(joints)), -1, 0, 3);
}

template <typename Real>
SkinnedPoints<Real> skinned_points(const geo::Character& c, const std::vector<int>& vertices) {
  const int64_t P = int64_t(vertices.size()), J = c.W.cols();
  Eigen::MatrixX3d points(P, 3);
  int64_t W = 1;
  for (int64_t i = 0; i < P; ++i) {
    points.row(i) = c.V.row(vertices[i]);
    W = std::max<int64_t>(W, (c.W.row(vertices[i]).array() > 0).count());
  }
  std::vector<int64_t> idx(P * W, 0);
  std::vector<Real> w(P * W, Real(0));
  for (int64_t i = 0; i < P; ++i) {
    int64_t k = 0;
    for (int64_t j = 0; j < J; ++j)
      if (c.W(vertices[i], j) > 0) idx[i * W + k] = j, w[i * W + k] = Real(c.W(vertices[i], j)), ++k;
  }
  return {tensor_of<Real>(points), tensor_of<Real>(c.rest_joints), ag::Index(ag::Shape{P, W}, idx),
          Tensor<Real>::from_values({P, W}, w)};
}

template <typename Real>
Tensor<Real> end_effector_rotations(const Tensor<Real>& transforms) {
  return joint_rotations(transforms, end_effector_joints());
}

#define MESHRET_INSTANTIATE(Real)                                                                            \
  template Tensor<Real> rot6d_to_matrix(const Tensor<Real>&);                                                \
  template Tensor<Real> matrix_to_rot6d(const Tensor<Real>&);                                                \
  template Tensor<Real> quaternions_to_matrices<Real>(const Eigen::MatrixX4d&, const std::vector<int64_t>&); \
  template Rig<Real> make_rig<Real>(const geo::Character&, const SensorSet&);                                \
  template Tensor<Real> pose_skeleton(const Rig<Real>&, const Tensor<Real>&, const Tensor<Real>&);           \
  template PosedSensors<Real> pose_sensors(const Rig<Real>&, const Tensor<Real>&);                           \
  template Tensor<Real> end_effector_rotations(const Tensor<Real>&);                                         \
  template SkinnedPoints<Real> skinned_points<Real>(const geo::Character&, const std::vector<int>&);         \
  template Tensor<Real> joint_rotations(const Tensor<Real>&, const std::vector<int64_t>&);
MESHRET_INSTANTIATE(float)
MESHRET_INSTANTIATE(double)

}  // namespace meshret
