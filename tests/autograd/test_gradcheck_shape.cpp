// Gradient checks of the shape ops, with reuse (the same input read twice) where it applies.
#include <doctest/doctest.h>

#include "tests/autograd/gradcheck.h"

using namespace ag;
using namespace ag::testing;
using T = Tensor<double>;
using Ts = std::vector<T>;

GRADCHECK_OP(reshape) {
  Rng rng(41);
  CHECK_GRADIENTS([](const Ts& x) { return reshape(x[0], {4, -1}); }, {random_tensor({2, 3, 4}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return reshape(x[0], {6}); }, {random_tensor({2, 3}, rng)});
  CHECK_GRADIENTS(
      [](const Ts& x) {
        return mul(reshape(x[0], {3, 2}), reshape(x[0], {3, 2}));
      },
      {random_tensor({6}, rng)});
}

GRADCHECK_OP(permute) {
  Rng rng(42);
  CHECK_GRADIENTS([](const Ts& x) { return permute(x[0], {1, 0}); }, {random_tensor({3, 4}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return permute(x[0], {2, 0, 3, 1}); }, {random_tensor({2, 3, 4, 2}, rng)});
}

GRADCHECK_OP(slice) {
  Rng rng(43);
  CHECK_GRADIENTS([](const Ts& x) { return slice(x[0], 0, 1, 3); }, {random_tensor({4}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return slice(x[0], 1, 0, 2); }, {random_tensor({3, 4, 2}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return mul(slice(x[0], -1, 0, 2), slice(x[0], -1, 1, 3)); },
                  {random_tensor({2, 3}, rng)});
}

GRADCHECK_OP(concat) {
  Rng rng(44);
  CHECK_GRADIENTS([](const Ts& x) { return concat(x, 1); },
                  {random_tensor({2, 1, 3}, rng), random_tensor({2, 3, 3}, rng), random_tensor({2, 2, 3}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return concat<double>({x[0], x[0]}, 0); }, {random_tensor({3}, rng)});
}

GRADCHECK_OP(stack) {
  Rng rng(45);
  CHECK_GRADIENTS([](const Ts& x) { return stack(x, 0); }, {random_tensor({2, 3}, rng), random_tensor({2, 3}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return stack(x, -1); }, {random_tensor({4}, rng), random_tensor({4}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return stack<double>({x[0], x[0], x[0]}, 1); }, {random_tensor({2, 2}, rng)});
}

GRADCHECK_OP(index_select) {
  Rng rng(46);
  CHECK_GRADIENTS([](const Ts& x) { return index_select(x[0], 0, Index({2, 0, 2, 1})); }, {random_tensor({3, 2}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return index_select(x[0], 1, Index({1, 1})); }, {random_tensor({2, 3, 2}, rng)});
}

GRADCHECK_OP(concat_rows) {
  Rng rng(52);
  // A dense part, a table looked up twice (rows repeated, so the table's gradient sums), and a
  // second dense part; and a table alone.
  const Index a({2, 0, 2, 1, 1, 0}), b({0, 0, 1, 2, 2, 2});
  CHECK_GRADIENTS([&](const Ts& x) { return concat_rows<double>({{x[0]}, {x[1], &a}, {x[1], &b}, {x[2]}}, Shape{2, 3}); },
                  {random_tensor({2, 3, 2}, rng), random_tensor({3, 4}, rng), random_tensor({2, 3, 1}, rng)});
  CHECK_GRADIENTS([&](const Ts& x) { return concat_rows<double>({{x[0], &a}}, Shape{6}); }, {random_tensor({3, 2}, rng)});
}

TEST_CASE("concat_rows gives the values and gradients of index_select, reshape and concat, bit for bit") {
  ag::Rng rng(53);
  const int64_t N = 40, K = 7, V = 9;
  std::vector<int64_t> ri(N * K), rj(N * K);
  for (int64_t q = 0; q < N * K; ++q) ri[size_t(q)] = int64_t(rng.uniform() * V) % V, rj[size_t(q)] = (q * 5) % V;
  const Index li(ri), lj(rj);
  auto leaves = [&] {
    ag::Rng r(54);
    return std::vector<Tensor<float>>{Tensor<float>::randn({N, K, 4}, r), Tensor<float>::randn({V, 8}, r).set_requires_grad(),
                                      Tensor<float>::randn({N, K, 3}, r)};
  };
  std::vector<Tensor<float>> x = leaves(), y = leaves();
  x[0].set_requires_grad();
  y[0].set_requires_grad();
  const Tensor<float> upstream = Tensor<float>::randn({N, K, 23}, rng);
  const Tensor<float> fused = concat_rows<float>({{x[0]}, {x[1], &li}, {x[1], &lj}, {x[2]}}, Shape{N, K});
  const Tensor<float> composed = concat<float>(
      {y[0], reshape(index_select(y[1], 0, li), {N, K, 8}), reshape(index_select(y[1], 0, lj), {N, K, 8}), y[2]}, -1);
  REQUIRE(fused.to_vector() == composed.to_vector());
  sum(mul(fused, upstream)).backward();
  sum(mul(composed, upstream)).backward();
  CHECK(x[0].grad().to_vector() == y[0].grad().to_vector());
  CHECK(x[1].grad().to_vector() == y[1].grad().to_vector());
  CHECK_THROWS_WITH_AS(concat_rows<float>({{x[1], &li}}, Shape{N}), doctest::Contains("looked up by 280 rows"),
                       std::exception);
  const Index out_of_range({0, 1, int64_t(V)});
  CHECK_THROWS_WITH_AS(concat_rows<float>({{x[1], &out_of_range}}, Shape{3}), doctest::Contains("out of range"),
                       std::exception);
}

GRADCHECK_OP(gather) {
  Rng rng(47);
  Index idx(Shape{2, 3}, {0, 2, 2, 1, 0, 1});
  CHECK_GRADIENTS([&](const Ts& x) { return gather(x[0], 1, idx); }, {random_tensor({2, 4}, rng)});
  Index idx0(Shape{3, 2}, {1, 0, 1, 1, 0, 0});
  CHECK_GRADIENTS([&](const Ts& x) { return gather(x[0], 0, idx0); }, {random_tensor({2, 3}, rng)});
}

GRADCHECK_OP(masked_fill) {
  Rng rng(48);
  Mask row(Shape{1, 3}, {1, 0, 1});
  CHECK_GRADIENTS([&](const Ts& x) { return masked_fill(x[0], row, -2.0); }, {random_tensor({2, 3}, rng)});
  Mask full(Shape{2, 2}, {0, 1, 1, 0});
  CHECK_GRADIENTS([&](const Ts& x) { return masked_fill(x[0], full, 0.0); }, {random_tensor({2, 2}, rng)});
}

GRADCHECK_OP(where) {
  Rng rng(49);
  Mask m(Shape{2, 3}, {1, 0, 1, 0, 0, 1});
  CHECK_GRADIENTS([&](const Ts& x) { return where(m, x[0], x[1]); },
                  {random_tensor({2, 3}, rng), random_tensor({2, 3}, rng)});
  CHECK_GRADIENTS([&](const Ts& x) { return where(m, x[0], x[1]); },
                  {random_tensor({3}, rng), random_tensor({2, 1}, rng)});
  CHECK_GRADIENTS([&](const Ts& x) { return where(m, x[0], x[0]); }, {random_tensor({2, 3}, rng)});
}
