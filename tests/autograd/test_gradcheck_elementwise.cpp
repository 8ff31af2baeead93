// Gradient checks of the element-wise ops: random shapes of rank 1 to 4, broadcasting in both
// directions, and reused inputs (x op x).
#include <doctest/doctest.h>

#include "tests/autograd/gradcheck.h"

using namespace ag;
using namespace ag::testing;
using T = Tensor<double>;
using Ts = std::vector<T>;

namespace {

// A shape that broadcasts against `s`: some axes set to 1, possibly fewer leading axes.
Shape broadcastable(const Shape& s, Rng& rng) {
  std::vector<int64_t> dims = s.dims();
  for (int64_t& d : dims)
    if (rng.below(2)) d = 1;
  if (!dims.empty() && rng.below(2)) dims.erase(dims.begin());
  return Shape(dims);
}

// Checks a binary op on same-shape, broadcast (both ways) and reused inputs; `make_b` draws the
// second operand (for div, away from zero).
template <typename Op, typename MakeB>
void check_binary(Op op, MakeB make_b) {
  Rng rng(11);
  for (int rank = 1; rank <= 4; ++rank) {
    Shape s = random_shape(rng, rank, 1, 4);
    Shape sb = broadcastable(s, rng);
    CHECK_GRADIENTS([&](const Ts& x) { return op(x[0], x[1]); }, {random_tensor(s, rng), make_b(s, rng)});
    CHECK_GRADIENTS([&](const Ts& x) { return op(x[0], x[1]); }, {random_tensor(s, rng), make_b(sb, rng)});
    CHECK_GRADIENTS([&](const Ts& x) { return op(x[0], x[1]); }, {random_tensor(sb, rng), make_b(s, rng)});
    CHECK_GRADIENTS([&](const Ts& x) { return op(x[0], x[0]); }, {make_b(s, rng)});
  }
  // Non-square broadcast of a column against a row.
  CHECK_GRADIENTS([&](const Ts& x) { return op(x[0], x[1]); }, {random_tensor({3, 1}, rng), make_b({1, 5}, rng)});
}

auto any_values = [](const Shape& s, Rng& rng) { return random_tensor(s, rng); };
auto nonzero_values = [](const Shape& s, Rng& rng) { return random_away_from_zero(s, rng, 0.5); };

// Checks a unary op on rank 1 to 4, and through x * f(x) (reuse).
template <typename Op, typename Make>
void check_unary(Op op, Make make) {
  Rng rng(12);
  for (int rank = 1; rank <= 4; ++rank) {
    Shape s = random_shape(rng, rank, 1, 4);
    CHECK_GRADIENTS([&](const Ts& x) { return op(x[0]); }, {make(s, rng)});
  }
  CHECK_GRADIENTS([&](const Ts& x) { return mul(x[0], op(x[0])); }, {make(Shape{2, 3}, rng)});
}

auto positive_values = [](const Shape& s, Rng& rng) { return random_tensor(s, rng, 0.5, 2.0); };
auto kinked_values = [](const Shape& s, Rng& rng) { return random_away_from_zero(s, rng, 0.1); };

}  // namespace

GRADCHECK_OP(add) {
  check_binary([](const T& a, const T& b) { return add(a, b); }, any_values);
}
GRADCHECK_OP(sub) {
  check_binary([](const T& a, const T& b) { return sub(a, b); }, any_values);
}
GRADCHECK_OP(mul) {
  check_binary([](const T& a, const T& b) { return mul(a, b); }, any_values);
}
GRADCHECK_OP(div) {
  check_binary([](const T& a, const T& b) { return div(a, b); }, nonzero_values);
}
GRADCHECK_OP(neg) {
  check_unary([](const T& x) { return neg(x); }, any_values);
}
GRADCHECK_OP(add_scalar) {
  check_unary([](const T& x) { return add_scalar(x, 0.7); }, any_values);
}
GRADCHECK_OP(mul_scalar) {
  check_unary([](const T& x) { return mul_scalar(x, -1.3); }, any_values);
}
GRADCHECK_OP(exp) {
  check_unary([](const T& x) { return exp(x); }, any_values);
}
GRADCHECK_OP(log) {
  check_unary([](const T& x) { return log(x); }, positive_values);
}
GRADCHECK_OP(sqrt) {
  check_unary([](const T& x) { return sqrt(x); }, positive_values);
}
GRADCHECK_OP(pow) {
  check_unary([](const T& x) { return pow(x, 2.5); }, positive_values);
  check_unary([](const T& x) { return pow(x, -1.0); }, positive_values);
  check_unary([](const T& x) { return pow(x, 3.0); }, any_values);
}
GRADCHECK_OP(abs) {
  check_unary([](const T& x) { return abs(x); }, kinked_values);
}
GRADCHECK_OP(clamp) {
  // Bounds at +-0.5 with values at least 0.1 from zero and from the bounds.
  auto values = [](const Shape& s, Rng& rng) {
    T t = random_away_from_zero(s, rng, 0.1);
    for (int64_t i = 0; i < t.numel(); ++i)
      if (std::abs(std::abs(t.data()[i]) - 0.5) < 0.05) t.data()[i] *= 1.3;
    return t;
  };
  check_unary([](const T& x) { return clamp(x, -0.5, 0.5); }, values);
}
GRADCHECK_OP(relu) {
  check_unary([](const T& x) { return relu(x); }, kinked_values);
}
GRADCHECK_OP(leaky_relu) {
  check_unary([](const T& x) { return leaky_relu(x, 0.2); }, kinked_values);
}
GRADCHECK_OP(gelu) {
  check_unary([](const T& x) { return gelu(x); }, [](const Shape& s, Rng& r) { return random_tensor(s, r, -3, 3); });
}
GRADCHECK_OP(tanh) {
  check_unary([](const T& x) { return tanh(x); }, any_values);
}
GRADCHECK_OP(sigmoid) {
  check_unary([](const T& x) { return sigmoid(x); }, any_values);
}
