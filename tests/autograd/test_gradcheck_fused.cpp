// Gradient checks of the fused ops.
#include <doctest/doctest.h>

#include "tests/autograd/gradcheck.h"

using namespace ag;
using namespace ag::testing;
using T = Tensor<double>;
using Ts = std::vector<T>;

GRADCHECK_OP(softmax) {
  Rng rng(51);
  for (int rank = 1; rank <= 4; ++rank)
    CHECK_GRADIENTS([](const Ts& x) { return softmax(x[0]); },
                    {random_tensor(random_shape(rng, rank, 1, 4), rng, -2, 2)});
  CHECK_GRADIENTS([](const Ts& x) { return mul(x[0], softmax(x[0])); }, {random_tensor({3, 4}, rng)});
}

GRADCHECK_OP(log_softmax) {
  Rng rng(52);
  for (int rank = 1; rank <= 4; ++rank)
    CHECK_GRADIENTS([](const Ts& x) { return log_softmax(x[0]); },
                    {random_tensor(random_shape(rng, rank, 1, 4), rng, -2, 2)});
}

GRADCHECK_OP(layer_norm) {
  Rng rng(53);
  auto ln = [](const Ts& x) { return layer_norm(x[0], x[1], x[2]); };
  CHECK_GRADIENTS(ln, {random_tensor({5}, rng), random_tensor({5}, rng), random_tensor({5}, rng)});
  CHECK_GRADIENTS(ln, {random_tensor({2, 3, 4}, rng), random_tensor({4}, rng), random_tensor({4}, rng)});
}

GRADCHECK_OP(linear) {
  Rng rng(54);
  auto lin = [](const Ts& x) { return linear(x[0], x[1], x[2]); };
  CHECK_GRADIENTS(lin, {random_tensor({4, 3}, rng), random_tensor({5, 3}, rng), random_tensor({5}, rng)});
  CHECK_GRADIENTS(lin, {random_tensor({2, 3, 4}, rng), random_tensor({2, 4}, rng), random_tensor({2}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return linear(x[0], x[1]); },
                  {random_tensor({3}, rng), random_tensor({2, 3}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return linear(x[0], x[0]); }, {random_tensor({3, 3}, rng)});  // reuse
}

GRADCHECK_OP(cosine_similarity) {
  Rng rng(55);
  auto cs = [](int axis) { return [axis](const Ts& x) { return cosine_similarity(x[0], x[1], axis); }; };
  CHECK_GRADIENTS(cs(-1), {random_tensor({4, 3}, rng), random_tensor({4, 3}, rng)});
  CHECK_GRADIENTS(cs(0), {random_tensor({3, 2, 2}, rng), random_tensor({3, 2, 2}, rng)});
  CHECK_GRADIENTS([](const Ts& x) { return cosine_similarity(x[0], x[0]); }, {random_tensor({2, 5}, rng)});
  // Safe at zero length: with |a| below eps the gradient stays finite and correct.
  CHECK_GRADIENTS([](const Ts& x) { return cosine_similarity(x[0], x[1], -1, 0.5); },
                  {random_tensor({3, 3}, rng, -0.1, 0.1), random_tensor({3, 3}, rng)});
}
