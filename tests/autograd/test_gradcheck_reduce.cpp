// Gradient checks of the reductions: every axis of rank 1 to 4, keepdim both ways, and all.
#include <doctest/doctest.h>

#include "tests/autograd/gradcheck.h"

using namespace ag;
using namespace ag::testing;
using T = Tensor<double>;
using Ts = std::vector<T>;

namespace {

// Checks op(x, axis, keepdim) on every axis (also negative), and op_all(x).
template <typename Op, typename All, typename Make>
void check_reduction(Op op, All op_all, Make make) {
  Rng rng(21);
  for (int rank = 1; rank <= 4; ++rank) {
    Shape s = random_shape(rng, rank, 2, 4);
    for (int axis = -rank; axis < rank; ++axis)
      for (bool keepdim : {false, true})
        CHECK_GRADIENTS([&](const Ts& x) { return op(x[0], axis, keepdim); }, {make(s, rng)});
    CHECK_GRADIENTS([&](const Ts& x) { return op_all(x[0]); }, {make(s, rng)});
  }
  // Reuse: x * reduce(x, keepdim) broadcasts the reduction back over x.
  CHECK_GRADIENTS([&](const Ts& x) { return mul(x[0], op(x[0], 1, true)); }, {make(Shape{3, 4}, rng)});
}

auto any_values = [](const Shape& s, Rng& rng) { return random_tensor(s, rng); };
auto distinct_values = [](const Shape& s, Rng& rng) { return random_distinct(s, rng); };

}  // namespace

GRADCHECK_OP(sum) {
  check_reduction([](const T& x, int a, bool k) { return sum(x, a, k); }, [](const T& x) { return sum(x); },
                  any_values);
}
GRADCHECK_OP(mean) {
  check_reduction([](const T& x, int a, bool k) { return mean(x, a, k); }, [](const T& x) { return mean(x); },
                  any_values);
}
GRADCHECK_OP(max) {
  check_reduction([](const T& x, int a, bool k) { return max(x, a, k); }, [](const T& x) { return max(x); },
                  distinct_values);
}
GRADCHECK_OP(min) {
  check_reduction([](const T& x, int a, bool k) { return min(x, a, k); }, [](const T& x) { return min(x); },
                  distinct_values);
}
GRADCHECK_OP(norm) {
  check_reduction([](const T& x, int a, bool k) { return norm(x, a, k); },
                  [](const T& x) { return norm(reshape(x, {-1}), 0); }, any_values);
}
GRADCHECK_OP(normalize) {
  check_reduction([](const T& x, int a, bool) { return normalize(x, a); },
                  [](const T& x) { return normalize(reshape(x, {-1}), 0); }, any_values);
  // Below eps the denominator is the constant eps: the gradient is g / eps.
  Rng rng(22);
  CHECK_GRADIENTS([](const Ts& x) { return normalize(x[0], -1, 0.5); }, {random_tensor({4, 3}, rng, -0.1, 0.1)});
}
