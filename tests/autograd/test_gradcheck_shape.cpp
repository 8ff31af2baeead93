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
