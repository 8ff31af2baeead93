// The differentiable posing ops against the plain geometry/ versions, and their gradients.
#include <doctest/doctest.h>

#include <Eigen/Dense>

#include "geometry/forward_kinematics.h"
#include "geometry/rotation.h"
#include "geometry/skinning.h"
#include "meshret/posing.h"
#include "tests/autograd/gradcheck.h"
#include "tests/geometry/synth_character.h"

using namespace meshret;
using T = Tensor<double>;
using Ts = std::vector<T>;

namespace {

geo::Character tube_character() {
  geo::Character c = geo_test::synth_character(1.0);
  REQUIRE(geo::finalize_character(c).empty());
  return c;
}

// A random clip: F frames of 22 unit quaternions and root positions.
void random_clip(ag::Rng& rng, int frames, Eigen::MatrixX4d& Q, Eigen::MatrixX3d& root) {
  Q.resize(frames * 22, 4);
  root.resize(frames, 3);
  for (int i = 0; i < Q.rows(); ++i) {
    Eigen::Vector4d q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
    Q.row(i) = q.normalized().transpose();
  }
  for (int t = 0; t < frames; ++t) root.row(t) << rng.uniform(-50, 50), rng.uniform(50, 150), rng.uniform(-50, 50);
}

T root_tensor(const Eigen::MatrixX3d& root) {
  T r = T::empty({root.rows(), 3});
  for (int t = 0; t < root.rows(); ++t)
    for (int k = 0; k < 3; ++k) r.at({t, k}) = root(t, k);
  return r;
}

}  // namespace

TEST_CASE("6-D rotations match geometry/ both ways") {
  ag::Rng rng(1);
  T r6 = T::randn({50, 6}, rng);
  T R = rot6d_to_matrix(r6);
  for (int n = 0; n < 50; ++n) {
    Eigen::Matrix<double, 6, 1> v;
    for (int k = 0; k < 6; ++k) v[k] = r6.at({n, k});
    const Eigen::Matrix3d want = geo::rot6d_to_matrix(v);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) CHECK(std::abs(R.at({n, r, c}) - want(r, c)) < 1e-12);
    const Eigen::Matrix<double, 6, 1> back = geo::matrix_to_rot6d(want);
    T mine = matrix_to_rot6d(ag::slice(R, 0, n, n + 1));
    for (int k = 0; k < 6; ++k) CHECK(std::abs(mine.data()[k] - back[k]) < 1e-12);
  }
  auto result = ag::testing::gradcheck([](const Ts& x) { return rot6d_to_matrix(x[0]); }, {T::randn({4, 6}, rng)});
  INFO(result.message);
  CHECK(result.ok);
}

TEST_CASE("forward kinematics and skinning match geometry/ on a random clip") {
  const geo::Character c = tube_character();
  const SensorSet s = derive_sensors(c);
  const Rig<double> rig = make_rig<double>(c, s);
  ag::Rng rng(2);
  Eigen::MatrixX4d Q;
  Eigen::MatrixX3d root;
  random_clip(rng, 3, Q, root);
  const T G = pose_skeleton(rig, quaternions_to_matrices<double>(Q, {3, 22}), root_tensor(root));
  geo::Matrix3dList R;
  Eigen::MatrixX3d P;
  geo::forward_kinematics(c.skeleton, Q, root, R, P);
  double worst = 0;
  for (int t = 0; t < 3; ++t)
    for (int j = 0; j < 22; ++j)
      for (int r = 0; r < 3; ++r) {
        worst = std::max(worst, std::abs(G.at({t, j, r, 3}) - P(t * 22 + j, r)));
        for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(G.at({t, j, r, k}) - R[t * 22 + j](r, k)));
      }
  CHECK(worst < 1e-6);

  // Skinning every vertex with dense weights, against geometry/'s LBS.
  const int64_t V = c.vertex_count();
  std::vector<int64_t> idx(V * 22);
  std::vector<double> w(V * 22);
  T verts = T::empty({V, 3});
  for (int64_t v = 0; v < V; ++v) {
    for (int j = 0; j < 22; ++j) idx[v * 22 + j] = j, w[v * 22 + j] = c.W(v, j);
    for (int k = 0; k < 3; ++k) verts.at({v, k}) = c.V(v, k);
  }
  const T posed =
      ag::skin(G, verts, rig.rest_joints, ag::Index(ag::Shape{V, 22}, idx), T::from_values({V, 22}, w), false);
  worst = 0;
  for (int t = 0; t < 3; ++t) {
    const Eigen::MatrixX3d want = geo::linear_blend_skinning(c.V, c.W, c.rest_joints, R, P, t);
    for (int64_t v = 0; v < V; ++v)
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(posed.at({t, v, k}) - want(v, k)));
  }
  CHECK(worst < 1e-6);

  // End effectors: the world rotations of Head, hands and toe bases.
  const T ee = end_effector_rotations(G);
  CHECK(ee.shape() == ag::Shape{3, 5, 3, 3});
  CHECK(std::abs(ee.at({1, 2, 0, 1}) - R[22 + geo::RightHand](0, 1)) < 1e-12);
}

TEST_CASE("sensors posed in the rest pose stay where they were derived") {
  const geo::Character c = tube_character();
  const SensorSet s = derive_sensors(c);
  const Rig<double> rig = make_rig<double>(c, s);
  Eigen::MatrixX4d Q = geo::identity_rotations(1, 22);
  Eigen::MatrixX3d root = c.rest_joints.row(0);
  const PosedSensors<double> posed =
      pose_sensors(rig, pose_skeleton(rig, quaternions_to_matrices<double>(Q, {1, 22}), root_tensor(root)));
  CHECK(posed.p.shape() == ag::Shape{1, 288, 3});
  CHECK(posed.t.shape() == ag::Shape{1, 288, 3, 3});
  double worst = 0;
  for (int i = 0; i < 288; ++i)
    for (int r = 0; r < 3 && s.valid[i]; ++r) {
      worst = std::max(worst, std::abs(posed.p.at({0, i, r}) - s.position(i, r)));
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(posed.t.at({0, i, r, k}) - s.frame[i](r, k)));
    }
  CHECK(worst < 1e-9);
}

TEST_CASE("gradient of posed sensors with respect to 6-D rotations and the root") {
  const geo::Character c = tube_character();
  std::vector<SensorCoord> few;
  for (int bone : {geo::LeftForeArm, geo::Spine1, geo::RightHand}) few.push_back({bone, 0.5, 0.3});
  const SensorSet s = derive_sensors(c, few);
  const Rig<double> rig = make_rig<double>(c, s);
  ag::Rng rng(3);
  auto f = [&](const Ts& x) {
    const PosedSensors<double> p = pose_sensors(rig, pose_skeleton(rig, rot6d_to_matrix(x[0]), x[1]));
    return ag::concat<double>({ag::reshape(p.p, {-1}), ag::reshape(p.t, {-1})}, 0);
  };
  auto result = ag::testing::gradcheck(f, {T::randn({2, 22, 6}, rng), T::randn({2, 3}, rng)});
  INFO(result.message);
  CHECK(result.ok);
}
