// Gradient checks of matmul (2-D, batched, broadcast batch axes, non-square), transpose, cross.
#include <doctest/doctest.h>

#include "tests/autograd/gradcheck.h"

using namespace ag;
using namespace ag::testing;
using T = Tensor<double>;
using Ts = std::vector<T>;

GRADCHECK_OP(matmul) {
  Rng rng(31);
  auto mm = [](const Ts& x) { return matmul(x[0], x[1]); };
  CHECK_GRADIENTS(mm, {random_tensor({3, 5}, rng), random_tensor({5, 2}, rng)});
  CHECK_GRADIENTS(mm, {random_tensor({4, 3, 5}, rng), random_tensor({4, 5, 2}, rng)});
  CHECK_GRADIENTS(mm, {random_tensor({2, 3, 3, 4}, rng), random_tensor({4, 2}, rng)});               // b broadcast
  CHECK_GRADIENTS(mm, {random_tensor({1, 3, 4}, rng), random_tensor({2, 1, 4, 5}, rng)});            // both broadcast
  CHECK_GRADIENTS([](const Ts& x) { return matmul(x[0], x[0]); }, {random_tensor({2, 4, 4}, rng)});  // reuse
  // Large enough for the row-parallel path of the GEMM (M x N x K >= 2^18, two row blocks).
  CHECK_GRADIENTS(mm, {random_tensor({130, 48}, rng), random_tensor({48, 48}, rng)},
                  GradCheckOptions{.max_elements = 300});
}

GRADCHECK_OP(transpose) {
  Rng rng(32);
  for (int rank = 2; rank <= 4; ++rank)
    CHECK_GRADIENTS([](const Ts& x) { return transpose(x[0]); }, {random_tensor(random_shape(rng, rank, 1, 4), rng)});
  CHECK_GRADIENTS([](const Ts& x) { return matmul(x[0], transpose(x[0])); }, {random_tensor({3, 5}, rng)});
}

GRADCHECK_OP(cross) {
  Rng rng(33);
  auto c = [](int axis) { return [axis](const Ts& x) { return cross(x[0], x[1], axis); }; };
  CHECK_GRADIENTS(c(-1), {random_tensor({3}, rng), random_tensor({3}, rng)});
  CHECK_GRADIENTS(c(-1), {random_tensor({4, 2, 3}, rng), random_tensor({4, 2, 3}, rng)});
  CHECK_GRADIENTS(c(1), {random_tensor({2, 3, 4}, rng), random_tensor({2, 3, 4}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return cross(x[0], x[0]); }, {random_tensor({5, 3}, rng)});
}
