// Gradient checks and hand-computed values of the kinematics ops.
#include <doctest/doctest.h>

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
