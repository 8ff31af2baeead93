#include "geometry/resample.h"
#include "geometry/rotation.h"

#include "test_util.h"

using namespace geo;

TEST_CASE("resample: 60 -> 30 fps is exactly every second frame - 30 -> 60 interpolates") {
  std::mt19937 rng(8);
  const int T = 11, J = 3;
  Eigen::MatrixX4d Q(T * J, 4);
  for (int i = 0; i < T * J; ++i) Q.row(i) = quat_to_row(geo_test::random_quat(rng)).transpose();
  Eigen::MatrixX3d root = Eigen::MatrixX3d::Random(T, 3);
  Eigen::MatrixX4d Qo;
  Eigen::MatrixX3d ro;
  resample_clip(Q, root, J, 1.0 / 60, 1.0 / 30, Qo, ro);
  REQUIRE(ro.rows() == 6);
  for (int k = 0; k < 6; ++k) {
    CHECK(ro.row(k) == root.row(2 * k));
    for (int j = 0; j < J; ++j) CHECK(Qo.row(k * J + j) == Q.row(2 * k * J + j));
  }
  // Upsampling: odd output frames are the slerp midpoints.
  resample_clip(Q, root, J, 1.0 / 30, 1.0 / 60, Qo, ro);
  REQUIRE(ro.rows() == 21);
  const Eigen::Quaterniond mid =
      slerp(quat_from_row(Q.row(4 * J + 1).transpose()), quat_from_row(Q.row(5 * J + 1).transpose()), 0.5);
  CHECK((quat_to_matrix(quat_from_row(Qo.row(9 * J + 1).transpose())) - quat_to_matrix(mid)).norm() < 1e-12);
  CHECK((ro.row(9) - 0.5 * (root.row(4) + root.row(5))).norm() < 1e-12);
  // 60 -> 24 fps: 10 input frames span 1/6 s -> frames at 0, 1/24, ..., 4/24.
  resample_clip(Q, root, J, 1.0 / 60, 1.0 / 24, Qo, ro);
  CHECK(ro.rows() == 5);
  CHECK_THROWS_AS(resample_clip(Q.topRows(5), root, J, 1, 1, Qo, ro), std::invalid_argument);
}
