#include "geometry/forward_kinematics.h"
#include "geometry/rotation.h"
#include "geometry/skinning.h"

#include "test_util.h"

using namespace geo;

TEST_CASE("FK of a two-joint chain by hand") {
  Skeleton s;
  s.names = {"root", "elbow", "tip"};
  s.parents = {-1, 0, 1};
  s.offsets.resize(3, 3);
  s.offsets << 0, 0, 0, 10, 0, 0, 5, 0, 0;
  Eigen::MatrixX4d Q = identity_rotations(2, 3);
  Eigen::MatrixX3d root(2, 3);
  root << 0, 0, 0, 1, 2, 3;
  // Frame 1: root and elbow both 90 degrees about Z.
  const Eigen::Vector4d q90 = quat_to_row(axis_angle_to_quat(Eigen::Vector3d(0, 0, M_PI / 2)));
  Q.row(3) = q90.transpose();
  Q.row(4) = q90.transpose();
  Matrix3dList R;
  Eigen::MatrixX3d P;
  forward_kinematics(s, Q, root, R, P);
  REQUIRE(P.rows() == 6);
  CHECK((P.row(0) - Eigen::RowVector3d(0, 0, 0)).norm() < 1e-12);
  CHECK((P.row(1) - Eigen::RowVector3d(10, 0, 0)).norm() < 1e-12);
  CHECK((P.row(2) - Eigen::RowVector3d(15, 0, 0)).norm() < 1e-12);
  CHECK((P.row(3) - Eigen::RowVector3d(1, 2, 3)).norm() < 1e-12);
  CHECK((P.row(4) - Eigen::RowVector3d(1, 12, 3)).norm() < 1e-12);
  CHECK((P.row(5) - Eigen::RowVector3d(-4, 12, 3)).norm() < 1e-12);
  CHECK((R[5] - axis_rotation(Axis::Z, M_PI)).norm() < 1e-12);
  CHECK((rest_joint_positions(s) - P.topRows(3)).norm() < 1e-12);
}

TEST_CASE("FK rejects mismatched sizes") {
  Skeleton s;
  s.names = {"a", "b"};
  s.parents = {-1, 0};
  s.offsets = Eigen::MatrixX3d::Zero(2, 3);
  Matrix3dList R;
  Eigen::MatrixX3d P;
  CHECK_THROWS_AS(forward_kinematics(s, identity_rotations(3, 2), Eigen::MatrixX3d::Zero(2, 3), R, P),
                  std::invalid_argument);
}

namespace {
// Cylinder along +x from 0 to 20, radius 1, rings every 1 unit, 12 sides.
void cylinder(Eigen::MatrixX3d& V) {
  const int rings = 21, sides = 12;
  V.resize(rings * sides, 3);
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < sides; ++s) {
      const double a = 2 * M_PI * s / sides;
      V.row(r * sides + s) << r, std::cos(a), std::sin(a);
    }
}
}  // namespace

TEST_CASE("LBS of a bent cylinder by hand - fast form equals plain form") {
  Skeleton s;
  s.names = {"upper", "lower"};
  s.parents = {-1, 0};
  s.offsets.resize(2, 3);
  s.offsets << 0, 0, 0, 10, 0, 0;
  Eigen::MatrixX3d V0;
  cylinder(V0);
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(V0.rows(), 2);
  for (int v = 0; v < V0.rows(); ++v) {
    const double x = V0(v, 0);
    if (x < 10) W(v, 0) = 1;
    else if (x > 10) W(v, 1) = 1;
    else W(v, 0) = W(v, 1) = 0.5;
  }
  Eigen::MatrixX4d Q = identity_rotations(1, 2);
  Q.row(1) = quat_to_row(axis_angle_to_quat(Eigen::Vector3d(0, 0, M_PI / 2))).transpose();
  Matrix3dList R;
  Eigen::MatrixX3d P;
  forward_kinematics(s, Q, Eigen::MatrixX3d::Zero(1, 3), R, P);
  const Eigen::MatrixX3d P0 = rest_joint_positions(s);
  const Eigen::MatrixX3d Vp = linear_blend_skinning(V0, W, P0, R, P);
  for (int v = 0; v < V0.rows(); ++v) {
    const Eigen::RowVector3d x = V0.row(v);
    Eigen::RowVector3d expect;
    const Eigen::RowVector3d bent(10 - x(1), x(0) - 10, x(2));  // Rz(90) about (10,0,0)
    if (x(0) < 10) expect = x;
    else if (x(0) > 10) expect = bent;
    else expect = 0.5 * (x + bent);
    CHECK((Vp.row(v) - expect).norm() < 1e-12);
  }
  // The posed lower half stays at radius 1 around the bent axis (the line x = 10, z = 0).
  for (int v = 0; v < V0.rows(); ++v)
    if (V0(v, 0) > 10) CHECK(std::hypot(Vp(v, 0) - 10, Vp(v, 2)) == doctest::Approx(1.0));

  const Eigen::MatrixXd M = lbs_matrix(V0, W);
  const Eigen::MatrixXd A = lbs_transforms(P0, R, P);
  CHECK(((M * A) - Vp).norm() < 1e-10);
}

namespace {
// Joints a -> b -> c with the given offsets (3 x 3).
Skeleton chain_of_three(const Eigen::MatrixX3d& offsets) {
  Skeleton s;
  s.names = {"a", "b", "c"};
  s.parents = {-1, 0, 1};
  s.offsets = offsets;
  return s;
}
}  // namespace

TEST_CASE("rest pose skinning returns the rest mesh - random smooth weights - clip frames") {
  std::mt19937 rng(7);
  Eigen::MatrixX3d offsets(3, 3);
  offsets << 1, 2, 3, 0, 5, 0, 0, 4, 1;
  const Skeleton s = chain_of_three(offsets);
  Eigen::MatrixX3d V0 = Eigen::MatrixX3d::Random(50, 3) * 5;
  Eigen::MatrixXd W = (Eigen::MatrixXd::Random(50, 3).array() + 1.0).matrix();
  for (int v = 0; v < 50; ++v) W.row(v) /= W.row(v).sum();
  // Frame 0 rest (root at its rest position), frame 1 random.
  Eigen::MatrixX4d Q = identity_rotations(2, 3);
  for (int j = 0; j < 3; ++j) Q.row(3 + j) = quat_to_row(geo_test::random_quat(rng)).transpose();
  Eigen::MatrixX3d root(2, 3);
  root << 1, 2, 3, 0, 0, 0;
  Matrix3dList R;
  Eigen::MatrixX3d P;
  forward_kinematics(s, Q, root, R, P);
  const Eigen::MatrixX3d P0 = rest_joint_positions(s);
  CHECK((linear_blend_skinning(V0, W, P0, R, P, 0) - V0).norm() < 1e-12);
  const Eigen::MatrixXd M = lbs_matrix(V0, W);
  CHECK((M * lbs_transforms(P0, R, P, 1) - linear_blend_skinning(V0, W, P0, R, P, 1)).norm() < 1e-10);
  W.col(1).head(20).setZero();  // some zero weights for the sparse form
  for (int v = 0; v < 20; ++v) W.row(v) /= W.row(v).sum();
  const Eigen::MatrixXd dense = lbs_matrix(V0, W) * lbs_transforms(P0, R, P, 1);
  const Eigen::MatrixXd sparse = lbs_matrix_sparse(V0, W) * lbs_transforms(P0, R, P, 1);
  CHECK((dense - sparse).norm() < 1e-10);
  CHECK((dense - linear_blend_skinning(V0, W, P0, R, P, 1)).norm() < 1e-10);
  CHECK_THROWS_AS(linear_blend_skinning(V0, W, P0, R, P, 2), std::invalid_argument);
}

TEST_CASE("unskin_inverse gives back the mesh that skinning with the inverse maps posed, where skinning forward does not") {
  std::mt19937 rng(11);
  Eigen::MatrixX3d offsets(3, 3);
  offsets << 0, 1, 0, 3, 0, 0, 3, 0, 0;
  const Skeleton s = chain_of_three(offsets);
  const Eigen::MatrixX3d X = Eigen::MatrixX3d::Random(40, 3) * 4;
  Eigen::MatrixXd W = (Eigen::MatrixXd::Random(40, 3).array() + 1.0).matrix();
  for (int v = 0; v < 40; ++v) W.row(v) /= W.row(v).sum();
  W.row(0) << 1, 0, 0;  // a rigid vertex too
  Eigen::MatrixX4d Q = identity_rotations(1, 3);
  for (int j = 1; j < 3; ++j) Q.row(j) = quat_to_row(geo_test::random_quat(rng)).transpose();
  Matrix3dList R;
  Eigen::MatrixX3d P;
  forward_kinematics(s, Q, s.offsets.row(0), R, P);
  const Eigen::MatrixX3d P0 = rest_joint_positions(s);
  // The file's mesh: X skinned by the inverse maps G_j^-1(x) = R_j^T (x - P_j) + P0_j, by hand.
  Eigen::MatrixX3d V(40, 3);
  for (int v = 0; v < 40; ++v) {
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    for (int j = 0; j < 3; ++j)
      acc += W(v, j) * (R[j].transpose() * (X.row(v).transpose() - P.row(j).transpose()) + P0.row(j).transpose());
    V.row(v) = acc.transpose();
  }
  CHECK((unskin_inverse(V, W, P0, R, P) - X).cwiseAbs().maxCoeff() < 1e-9);
  // Skinning the file's mesh forward with G is off where the weights blend.
  CHECK((linear_blend_skinning(V, W, P0, R, P) - X).cwiseAbs().maxCoeff() > 1e-3);
  CHECK((linear_blend_skinning(V, W, P0, R, P) - X).row(0).norm() < 1e-9);  // but exact where rigid
  CHECK_THROWS_AS(unskin_inverse(V, W.leftCols(2), P0, R, P), std::invalid_argument);
}
