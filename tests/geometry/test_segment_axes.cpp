#include "geometry/segment_axes.h"

#include "synth_character.h"
#include "test_util.h"

using namespace geo;

TEST_CASE("bone axes: children, leaf extents, facing, sensor ray directions") {
  Character c = geo_test::synth_character();
  REQUIRE(finalize_character(c).empty());
  Eigen::MatrixX3d S(kMixamoJoints, 3), E(kMixamoJoints, 3);
  for (int j = 0; j < kMixamoJoints; ++j) {
    Eigen::Vector3d start, end;
    bone_axis(c, j, start, end);
    S.row(j) = start.transpose();
    E.row(j) = end.transpose();
  }
  CHECK(S == c.rest_joints);
  CHECK(E.row(Spine2) == c.rest_joints.row(Neck));
  CHECK(E.row(Hips) == c.rest_joints.row(Spine));
  CHECK(E.row(LeftFoot) == c.rest_joints.row(LeftToeBase));
  CHECK(E.row(LeftShoulder) == c.rest_joints.row(LeftArm));
  // The synthetic leaves are tubes of length 18 (head), 16 (hands), 8 (toes) from the joint.
  CHECK((E.row(Head) - (c.rest_joints.row(Head) + Eigen::RowVector3d(0, 18, 0))).norm() < 1e-9);
  CHECK((E.row(LeftHand) - (c.rest_joints.row(LeftHand) + Eigen::RowVector3d(16, 0, 0))).norm() < 1e-9);
  CHECK((E.row(LeftToeBase) - S.row(LeftToeBase)).norm() == doctest::Approx(8));
  Eigen::Vector3d a, b;
  CHECK_THROWS_AS(bone_axis(c, kMixamoJoints, a, b), std::invalid_argument);
  CHECK((facing_direction(c.rest_joints) - Eigen::Vector3d::UnitZ()).norm() < 1e-12);

  // Ray directions: unit, orthogonal to the bone, phi = 0 is forward, phi = pi/2 is f x b.
  const Eigen::Vector3d arm(1, 0, 0), fwd(0, 0, 1);
  CHECK((sensor_ray_direction(arm, fwd, 0) - fwd).norm() < 1e-12);
  CHECK((sensor_ray_direction(arm, fwd, M_PI / 2) - fwd.cross(arm)).norm() < 1e-12);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d b = quat_to_matrix(geo_test::random_quat(rng)).col(0);
    const Eigen::Vector3d d = sensor_ray_direction(b, fwd, u(rng));
    CHECK(d.norm() == doctest::Approx(1.0));
    CHECK(std::abs(d.dot(b)) < 1e-12);
  }
  // A bone nearly along forward (|cos| > 0.95) uses the up axis instead.
  const Eigen::Vector3d foot = Eigen::Vector3d(0, -0.2, 1).normalized();
  CHECK((sensor_ray_direction(foot, fwd, 0) - (Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY().dot(foot) * foot).normalized())
            .norm() < 1e-12);
}
