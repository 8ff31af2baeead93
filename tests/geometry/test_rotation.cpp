#include "geometry/rotation.h"

#include "test_util.h"

#include <cmath>

using namespace geo;

TEST_CASE("euler_to_matrix matches the hand-written products") {
  const Eigen::Vector3d a(0.3, -0.7, 1.1);
  const Eigen::Matrix3d Rx = axis_rotation(Axis::X, a[0]);
  const Eigen::Matrix3d Ry = axis_rotation(Axis::Y, a[1]);
  const Eigen::Matrix3d Rz = axis_rotation(Axis::Z, a[2]);
  CHECK((euler_to_matrix(a, {{Axis::X, Axis::Y, Axis::Z}, false}) - Rx * Ry * Rz).norm() < 1e-14);
  CHECK((euler_to_matrix(a, {{Axis::X, Axis::Y, Axis::Z}, true}) - Rz * Ry * Rx).norm() < 1e-14);
  // Rz(90) maps x to y (right-handed, column vectors).
  CHECK((axis_rotation(Axis::Z, M_PI / 2) * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm() < 1e-15);
  CHECK((axis_rotation(Axis::X, M_PI / 2) * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm() < 1e-15);
  CHECK((axis_rotation(Axis::Y, M_PI / 2) * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm() < 1e-15);
}

TEST_CASE("Euler round trip on random rotations, all six orders, intrinsic and extrinsic") {
  std::mt19937 rng(1);
  int checked = 0;
  for (const auto& axes : all_euler_axis_orders()) {
    for (bool ext : {false, true}) {
      const EulerOrder order{axes, ext};
      for (int i = 0; i < 500; ++i) {
        const Eigen::Matrix3d R = quat_to_matrix(geo_test::random_quat(rng));
        const Eigen::Vector3d e = matrix_to_euler(R, order);
        const Eigen::Matrix3d R2 = euler_to_matrix(e, order);
        CHECK_MESSAGE((R - R2).norm() < 1e-12, euler_axes_name(axes), (ext ? " extrinsic" : " intrinsic"));
        CHECK(std::abs(e[1]) <= M_PI / 2 + 1e-12);
        ++checked;
      }
      // Angles -> matrix -> angles returns the angles inside the principal range.
      const Eigen::Vector3d a(0.4, -0.9, 2.5);
      CHECK((matrix_to_euler(euler_to_matrix(a, order), order) - a).norm() < 1e-12);
    }
  }
  CHECK(checked == 6000);
}

TEST_CASE("Euler at gimbal lock still reproduces the matrix") {
  for (const auto& axes : all_euler_axis_orders())
    for (bool ext : {false, true})
      for (double mid : {M_PI / 2, -M_PI / 2}) {
        const EulerOrder order{axes, ext};
        const Eigen::Vector3d a(0.7, mid, -0.3);
        const Eigen::Matrix3d R = euler_to_matrix(a, order);
        CHECK((euler_to_matrix(matrix_to_euler(R, order), order) - R).norm() < 1e-9);
      }
}

TEST_CASE("parse_euler_axes") {
  std::array<Axis, 3> ax{};
  CHECK(parse_euler_axes("zyx", ax));
  CHECK(euler_axes_name(ax) == "ZYX");
  CHECK_FALSE(parse_euler_axes("XXY", ax));
  CHECK_FALSE(parse_euler_axes("XY", ax));
  CHECK_FALSE(parse_euler_axes("XYW", ax));
}

TEST_CASE("quaternion <-> matrix round trip, including near 180 degrees") {
  std::mt19937 rng(2);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Quaterniond q = geo_test::random_quat(rng);
    const Eigen::Quaterniond q2 = matrix_to_quat(quat_to_matrix(q));
    CHECK(std::abs(std::abs(q.coeffs().dot(q2.coeffs())) - 1.0) < 1e-12);
    CHECK(q2.w() >= 0);
  }
  // Exactly and nearly 180 degrees about assorted axes.
  for (int i = 0; i < 200; ++i) {
    Eigen::Vector3d axis = quat_to_matrix(geo_test::random_quat(rng)).col(0);
    for (double angle : {M_PI, M_PI - 1e-9, M_PI - 1e-5}) {
      const Eigen::Matrix3d R = axis_angle_to_matrix(axis * angle);
      const Eigen::Quaterniond q = matrix_to_quat(R);
      CHECK((quat_to_matrix(q) - R).norm() < 1e-10);
      const Eigen::Vector3d aa = matrix_to_axis_angle(R);
      CHECK((axis_angle_to_matrix(aa) - R).norm() < 1e-9);
      CHECK(aa.norm() <= M_PI + 1e-12);
    }
  }
}

TEST_CASE("axis-angle round trip and small angles") {
  std::mt19937 rng(3);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Quaterniond q = geo_test::random_quat(rng);
    const Eigen::Vector3d aa = quat_to_axis_angle(q);
    CHECK((axis_angle_to_matrix(aa) - quat_to_matrix(q)).norm() < 1e-12);
  }
  const Eigen::Vector3d tiny(1e-14, -2e-14, 3e-14);
  CHECK((quat_to_axis_angle(axis_angle_to_quat(tiny)) - tiny).norm() < 1e-20);
  CHECK((axis_angle_to_matrix(Eigen::Vector3d::Zero()) - Eigen::Matrix3d::Identity()).norm() == 0.0);
  // 90 degrees about Z.
  const Eigen::Matrix3d R = axis_angle_to_matrix(Eigen::Vector3d(0, 0, M_PI / 2));
  CHECK((R - axis_rotation(Axis::Z, M_PI / 2)).norm() < 1e-15);
}

TEST_CASE("slerp: endpoints, midpoint angle, shorter arc") {
  const Eigen::Quaterniond a = axis_angle_to_quat(Eigen::Vector3d(0, 0, 0.2));
  const Eigen::Quaterniond b = axis_angle_to_quat(Eigen::Vector3d(0, 0, 1.4));
  CHECK((quat_to_matrix(slerp(a, b, 0.0)) - quat_to_matrix(a)).norm() < 1e-14);
  CHECK((quat_to_matrix(slerp(a, b, 1.0)) - quat_to_matrix(b)).norm() < 1e-14);
  CHECK((quat_to_axis_angle(slerp(a, b, 0.25)) - Eigen::Vector3d(0, 0, 0.5)).norm() < 1e-12);
  // -b is the same rotation; slerp must take the short way.
  Eigen::Quaterniond nb = b;
  nb.coeffs() = -nb.coeffs();
  CHECK((quat_to_matrix(slerp(a, nb, 0.5)) - axis_angle_to_matrix(Eigen::Vector3d(0, 0, 0.8))).norm() < 1e-12);
  // Nearly equal quaternions: no NaN.
  const Eigen::Quaterniond c = axis_angle_to_quat(Eigen::Vector3d(0, 0, 0.2 + 1e-9));
  CHECK(slerp(a, c, 0.5).coeffs().allFinite());
}

TEST_CASE("6-D representation: round trip, Gram-Schmidt, degenerate input") {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 0.05);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Matrix3d R = quat_to_matrix(geo_test::random_quat(rng));
    const Eigen::Matrix<double, 6, 1> r = matrix_to_rot6d(R);
    CHECK((r.head<3>() - R.col(0)).norm() == 0.0);
    CHECK((rot6d_to_matrix(r) - R).norm() < 1e-12);
    // Perturbed and scaled input still gives a proper rotation.
    Eigen::Matrix<double, 6, 1> p = 3.0 * r;
    for (int k = 0; k < 6; ++k) p[k] += n(rng);
    const Eigen::Matrix3d M = rot6d_to_matrix(p);
    CHECK((M.transpose() * M - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    CHECK(std::abs(M.determinant() - 1.0) < 1e-12);
  }
  Eigen::Matrix<double, 6, 1> bad;
  bad << 1, 0, 0, 2, 0, 0;  // parallel columns
  const Eigen::Matrix3d M = rot6d_to_matrix(bad);
  CHECK(M.allFinite());
  CHECK(std::abs(M.determinant() - 1.0) < 1e-12);
  CHECK(rot6d_to_matrix(Eigen::Matrix<double, 6, 1>::Zero()).allFinite());
}

TEST_CASE("safe_inverse: free of scale, refuses a flattened axis, NaN and a zero last row") {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.block<3, 3>(0, 0) = axis_rotation(Axis::Y, 0.7);
  M.block<3, 1>(0, 3) = Eigen::Vector3d(3, -2, 40);
  REQUIRE(safe_inverse(M));
  CHECK((*safe_inverse(M) * M - Eigen::Matrix4d::Identity()).norm() < 1e-12);
  // A sound bind in tiny units: determinant 1e-15, far below the old 1e-12 threshold.
  Eigen::Matrix4d tiny = M;
  tiny.block<3, 3>(0, 0) *= 1e-5;
  CHECK(std::abs(tiny.determinant()) < 1e-12);
  REQUIRE(safe_inverse(tiny));
  CHECK((*safe_inverse(tiny) * tiny - Eigen::Matrix4d::Identity()).norm() < 1e-9);
  // Uniformly huge: fine too.
  Eigen::Matrix4d huge = M;
  huge.block<3, 3>(0, 0) *= 1e30;
  CHECK(safe_inverse(huge));
  // One axis flattened to 1e-11 of the others: the determinant (1e-11) passed the old test.
  Eigen::Matrix4d flat = M;
  flat.col(0).head<3>() *= 1e-11;
  CHECK(std::abs(flat.determinant()) > 1e-12);
  CHECK_FALSE(safe_inverse(flat));
  // 1e-8 of the others is still invertible (within the 1e-9 bound).
  Eigen::Matrix4d thin = M;
  thin.col(0).head<3>() *= 1e-8;
  CHECK(safe_inverse(thin));
  Eigen::Matrix4d nan = M;
  nan(1, 2) = std::nan("");
  CHECK_FALSE(safe_inverse(nan));
  CHECK_FALSE(safe_inverse(Eigen::Matrix4d::Zero()));
  Eigen::Matrix4d projective = M;  // a last row of zeros: the 4x4 has no inverse
  projective.row(3).setZero();
  CHECK_FALSE(safe_inverse(projective));
}
