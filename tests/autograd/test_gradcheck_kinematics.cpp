// Gradient checks and hand-computed values of the kinematics ops.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "autograd/kinematics.h"
#include "tests/autograd/gradcheck.h"

using namespace ag;
using namespace ag::testing;
using T = Tensor<double>;
using Ts = std::vector<T>;

namespace {
// A small tree: 0 root, 1 and 3 children of 0, 2 child of 1, 4 child of 3.
const std::vector<int> kParents{-1, 0, 1, 0, 3};
}  // namespace

GRADCHECK_OP(forward_kinematics) {
  Rng rng(61);
  auto fk = [](const Ts& x) { return forward_kinematics(x[0], x[1], x[2], kParents); };
  // Rotation inputs need not be orthonormal for the check: the op is bilinear in them.
  CHECK_GRADIENTS(fk, {random_tensor({5, 3, 3}, rng), random_tensor({5, 3}, rng), random_tensor({3}, rng)});
  CHECK_GRADIENTS(fk, {random_tensor({2, 3, 5, 3, 3}, rng), random_tensor({5, 3}, rng), random_tensor({2, 3, 3}, rng)});
}

GRADCHECK_OP(skin) {
  Rng rng(62);
  Index joints(Shape{4, 2}, {0, 1, 2, 1, 1, 1, 0, 2});
  for (bool directions : {false, true}) {
    INFO("directions ", directions);
    CHECK_GRADIENTS([&](const Ts& x) { return skin(x[0], x[1], x[2], joints, x[3], directions); },
                    {random_tensor({2, 3, 3, 4}, rng), random_tensor({4, 3}, rng), random_tensor({3, 3}, rng),
                     random_tensor({4, 2}, rng, 0, 1)});
  }
}

GRADCHECK_OP(solve3) {
  Rng rng(63);
  // Well-conditioned matrices: identity plus a small random part.
  T A = random_tensor({4, 3, 3}, rng, -0.3, 0.3);
  for (int n = 0; n < 4; ++n)
    for (int i = 0; i < 3; ++i) A.at({n, i, i}) += 1.5;
  CHECK_GRADIENTS([](const Ts& x) { return solve3(x[0], x[1]); }, {A, random_tensor({4, 3}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return solve3(x[0], x[1]); },
                  {reshape(A, {2, 2, 3, 3}), random_tensor({2, 2, 3}, rng)});
}

namespace {
// Well-conditioned frames: identity plus a small random part.
T random_frames(int64_t M, Rng& rng) {
  T A = random_tensor({M, 3, 3}, rng, -0.3, 0.3);
  for (int64_t n = 0; n < M; ++n)
    for (int64_t i = 0; i < 3; ++i) A.at({n, i, i}) += 1.5;
  return A;
}
// Pairs as the DMI lays them out: runs of one observer i, one pair padded (j = i).
const Index kPairI(Shape{7}, {0, 0, 0, 2, 2, 3, 1}), kPairJ(Shape{7}, {1, 2, 3, 0, 2, 1, 4});
}  // namespace

GRADCHECK_OP(relative_in_frame) {
  Rng rng(64);
  CHECK_GRADIENTS([](const Ts& x) { return relative_in_frame(x[0], x[1], kPairI, kPairJ); },
                  {random_frames(5, rng), random_tensor({5, 3}, rng)});
}

TEST_CASE("relative_in_frame: the values and gradients of solve3(A[i], p[j] - p[i]), errors named") {
  Rng rng(66);
  const T A = random_frames(5, rng), p = random_tensor({5, 3}, rng), g = random_tensor({7, 3}, rng);
  T fused[2] = {A.detach(), p.detach()}, composed[2] = {A.detach(), p.detach()};
  for (T* leaf : {&fused[0], &fused[1], &composed[0], &composed[1]}) leaf->set_requires_grad();
  T y = relative_in_frame(fused[0], fused[1], kPairI, kPairJ);
  T z = solve3(index_select(composed[0], 0, kPairI),
                     sub(index_select(composed[1], 0, kPairJ), index_select(composed[1], 0, kPairI)));
  y.backward(g);
  z.backward(g);
  // Equal up to rounding: whether the compiler fuses a multiply-add depends on the code around
  // it. (With GCC 12 the float training step's results are the composed ops' to the bit.)
  const auto same = [](const T& a, const T& b) {
    const std::vector<double> u = a.to_vector(), v = b.to_vector();
    REQUIRE(u.size() == v.size());
    for (size_t e = 0; e < u.size(); ++e) CHECK(u[e] == doctest::Approx(v[e]).epsilon(1e-14).scale(1e-14));
  };
  same(y, z);
  for (int k = 0; k < 2; ++k) same(fused[k].grad(), composed[k].grad());
  // By hand: the frame 2I sees the point 2 to 4 as half of it.
  const T two = T::from_values({2, 3, 3}, {2, 0, 0, 0, 2, 0, 0, 0, 2, 1, 0, 0, 0, 1, 0, 0, 0, 1});
  const T at = T::from_values({2, 3}, {0, 0, 0, 2, 4, 6});
  CHECK(relative_in_frame(two, at, Index(Shape{1}, {0}), Index(Shape{1}, {1})).to_vector() ==
        std::vector<double>{1, 2, 3});
  CHECK_THROWS_WITH_AS(relative_in_frame(T::zeros({2, 3, 3}), at, Index(Shape{1}, {1}), Index(Shape{1}, {0})),
                       doctest::Contains("frame 1 (pair 0) is singular"), Error);
  CHECK_THROWS_WITH_AS(relative_in_frame(two, at, Index(Shape{1}, {0}), Index(Shape{1}, {2})),
                       doctest::Contains("pair 0 (0, 2) is out of range for 2 rows"), Error);
  CHECK_THROWS_WITH_AS(relative_in_frame(two, T::zeros({3, 3}), Index(Shape{1}, {0}), Index(Shape{1}, {1})),
                       doctest::Contains("expected [2, 3] (one per frame)"), Error);
}

GRADCHECK_OP(axis_angle_to_matrix) {
  Rng rng(65);
  auto rodrigues = [](const Ts& x) { return axis_angle_to_matrix(x[0]); };
  // Angles up to about 3.4 rad, on both sides of theta = 1 where the factors switch from the
  // series to the closed forms.
  CHECK_GRADIENTS(rodrigues, {random_tensor({6, 3}, rng, -2, 2)});
  CHECK_GRADIENTS(rodrigues, {random_tensor({2, 3, 2, 3}, rng, -2, 2)});
  CHECK_GRADIENTS(rodrigues, {random_tensor({3}, rng)});
  // Exactly zero (where the refinement starts) and tiny, in rank-1 and rank-3 leading axes.
  CHECK_GRADIENTS(rodrigues, {T::zeros({4, 3})});
  CHECK_GRADIENTS(rodrigues, {T::zeros({2, 1, 2, 3})});
  CHECK_GRADIENTS(rodrigues, {mul_scalar(random_tensor({4, 3}, rng), 1e-7)});
  CHECK_GRADIENTS(rodrigues, {mul_scalar(random_tensor({1, 2, 2, 3}, rng), 1e-7)});
  // Just below and above theta = 1.
  CHECK_GRADIENTS(rodrigues, {T::from_values({2, 3}, {0.6, 0.0, 0.79999, 0.6, 0.0, 0.80001})});
}

TEST_CASE("axis_angle_to_matrix by hand, against Eigen::AngleAxisd, and at zero") {
  // 90 degrees about z takes x to y and y to -x.
  const T R = axis_angle_to_matrix(T::from_values({3}, {0, 0, M_PI / 2}));
  const std::vector<double> rz{0, -1, 0, 1, 0, 0, 0, 0, 1};
  REQUIRE(R.shape() == Shape{3, 3});
  for (int k = 0; k < 9; ++k) CHECK(R.data()[k] == doctest::Approx(rz[k]).epsilon(1e-15));
  // Random vectors of all sizes, including both sides of the series/closed-form switch.
  Rng rng(66);
  T w = random_tensor({40, 3}, rng, -2, 2);
  const double scales[] = {1e-9, 1e-4, 0.1, 0.5, 0.999999, 1.000001, 2};
  for (int n = 0; n < 7; ++n) {
    const double len =
        std::sqrt(w.at({n, 0}) * w.at({n, 0}) + w.at({n, 1}) * w.at({n, 1}) + w.at({n, 2}) * w.at({n, 2}));
    for (int i = 0; i < 3; ++i) w.at({n, i}) *= scales[n] / len;
  }
  const T Rs = axis_angle_to_matrix(w);
  REQUIRE(Rs.shape() == Shape{40, 3, 3});
  for (int n = 0; n < 40; ++n) {
    INFO("vector ", n);
    const Eigen::Vector3d v(w.at({n, 0}), w.at({n, 1}), w.at({n, 2}));
    const Eigen::Matrix3d want =
        v.norm() > 0 ? Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d got = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Rs.data() + n * 9);
    CHECK((got - want).cwiseAbs().maxCoeff() < 1e-15 * 8);
    CHECK((got.transpose() * got - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-14);
    CHECK(got.determinant() == doctest::Approx(1).epsilon(1e-14));
  }
  // At w = 0 the matrix is exactly I and its derivative along w_k is exactly [e_k]x.
  T zero = T::zeros({3});
  zero.set_requires_grad();
  T I = axis_angle_to_matrix(zero);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) CHECK(I.at({r, c}) == (r == c ? 1.0 : 0.0));
  // The upstream gradient [e_z]x picks out dR/dw . [e_z]x = (0, 0, 2).
  I.backward(T::from_values({3, 3}, {0, -1, 0, 1, 0, 0, 0, 0, 0}));
  CHECK(zero.grad().to_vector() == std::vector<double>{0, 0, 2});
  // float gives the same rotations to float precision; a wrong trailing axis names the op.
  const Tensor<float> Rf = axis_angle_to_matrix(Tensor<float>::from_values({3}, {0, 0, float(M_PI / 2)}));
  for (int k = 0; k < 9; ++k) CHECK(Rf.data()[k] == doctest::Approx(rz[k]).epsilon(1e-6));
  CHECK_THROWS_WITH_AS(axis_angle_to_matrix(T::zeros({2, 4})),
                       doctest::Contains("axis_angle_to_matrix: w has shape [2, 4], expected [.., 3]"), Error);
}

TEST_CASE("forward kinematics of a two-joint chain by hand") {
  // Root at (1, 0, 0) rotated 90 degrees about z; the child sits 2 along x in the root's frame.
  T local = T::zeros({2, 3, 3});
  const std::vector<double> rz{0, -1, 0, 1, 0, 0, 0, 0, 1};
  for (int k = 0; k < 9; ++k) local.data()[k] = rz[k];
  for (int i = 0; i < 3; ++i) local.at({1, i, i}) = 1;
  T off = T::from_values({2, 3}, {5, 5, 5, 2, 0, 0});  // the root's offset is not used
  T out = forward_kinematics(local, off, T::from_values({3}, {1, 0, 0}), {-1, 0});
  CHECK(out.shape() == Shape{2, 3, 4});
  CHECK(out.at({1, 0, 3}) == doctest::Approx(1));  // child at root + Rz * (2, 0, 0) = (1, 2, 0)
  CHECK(out.at({1, 1, 3}) == doctest::Approx(2));
  CHECK(out.at({1, 2, 3}) == doctest::Approx(0));
  CHECK(out.at({1, 0, 1}) == doctest::Approx(-1));  // the child's world rotation is Rz
  CHECK_THROWS_WITH_AS(forward_kinematics(local, off, T::zeros({3}), {-1, 1}),
                       doctest::Contains("joint 1 has parent 1"), Error);
}

TEST_CASE("skinning by identity transforms at the rest joints returns the rest points") {
  Rng rng(64);
  T joints_rest = random_tensor({2, 3}, rng);
  T G = T::zeros({2, 3, 4});
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 3; ++i) G.at({j, i, i}) = 1, G.at({j, i, 3}) = joints_rest.at({j, i});
  }
  T pts = random_tensor({3, 3}, rng);
  Index idx(Shape{3, 2}, {0, 1, 1, 0, 0, 0});
  T w = T::from_values({3, 2}, {0.3, 0.7, 1, 0, 0.5, 0.5});
  T y = skin(G, pts, joints_rest, idx, w, false);
  for (int64_t i = 0; i < 9; ++i) CHECK(y.data()[i] == doctest::Approx(pts.data()[i]));
  CHECK_THROWS_WITH_AS(skin(G, pts, joints_rest, Index(Shape{3, 2}, {0, 1, 2, 0, 0, 0}), w, false),
                       doctest::Contains("joint index 2 of point 1 is out of range for 2 joints"), Error);
}

TEST_CASE("solve3 values and a singular matrix") {
  T A = T::from_values({3, 3}, {2, 0, 0, 0, 4, 0, 0, 0, 8});
  CHECK(solve3(A, T::from_values({3}, {2, 2, 2})).to_vector() == std::vector<double>{1, 0.5, 0.25});
  CHECK_THROWS_WITH_AS(solve3(T::zeros({2, 3, 3}), T::zeros({2, 3})), doctest::Contains("matrix 0 is singular"), Error);
}
