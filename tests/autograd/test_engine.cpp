// The autograd engine: accumulation, reuse, no-grad, detach, graph release, deep graphs, leaks
// and determinism across thread counts.
#include <doctest/doctest.h>
#include <omp.h>

#include "autograd/ops.h"
#include "tests/autograd/gradcheck.h"

using namespace ag;
using T = Tensor<double>;

TEST_CASE("gradients accumulate where a value is used more than once") {
  T x = T::from_values({2}, {3, -2});
  x.set_requires_grad();
  T y = sum(add(mul(x, x), x));  // d/dx (x^2 + x) = 2x + 1
  y.backward();
  CHECK(x.grad().to_vector() == std::vector<double>{7, -3});
  // A second graph accumulates into the same leaf gradient until it is zeroed.
  sum(x).backward();
  CHECK(x.grad().to_vector() == std::vector<double>{8, -2});
  x.zero_grad();
  CHECK(!x.has_grad());
  sum(mul_scalar(x, 2.0)).backward();
  CHECK(x.grad().to_vector() == std::vector<double>{2, 2});
}

TEST_CASE("backward with an upstream gradient, and from a non-scalar without one") {
  T x = T::from_values({3}, {1, 2, 3});
  x.set_requires_grad();
  T y = mul_scalar(x, 2.0);
  CHECK_THROWS_WITH_AS(y.backward(), doctest::Contains("without an upstream gradient on a tensor of shape [3]"), Error);
  CHECK_THROWS_WITH_AS(y.backward(T::ones({2})), doctest::Contains("upstream gradient has shape [2]"), Error);
  y.backward(T::from_values({3}, {1, 0, -1}));
  CHECK(x.grad().to_vector() == std::vector<double>{2, 0, -2});
}

TEST_CASE("a released graph refuses a second backward instead of doubling gradients") {
  T x = T::scalar(2.0);
  x.set_requires_grad();
  T y = mul(x, x);
  y.backward();
  CHECK(x.grad().item() == 4);
  CHECK_THROWS_WITH_AS(y.backward(), doctest::Contains("already released"), Error);
  CHECK_THROWS_WITH_AS(add(y, x).backward(), doctest::Contains("already released"), Error);
  CHECK(x.grad().item() == 4);
}

TEST_CASE("no-grad scope, detach and leaves") {
  T x = T::from_values({2}, {1, 2});
  x.set_requires_grad();
  {
    NoGradGuard guard;
    T y = mul(x, x);
    CHECK(!y.requires_grad());
    CHECK(y.op() == OpKind::leaf);
  }
  CHECK(grad_enabled());
  T d = mul(x, x).detach();
  CHECK(!d.requires_grad());
  CHECK(d.to_vector() == std::vector<double>{1, 4});
  T z = mul(d, x);  // the detached factor is a constant
  sum(z).backward();
  CHECK(x.grad().to_vector() == std::vector<double>{1, 4});
  CHECK_THROWS_WITH_AS(z.set_requires_grad(), doctest::Contains("only leaves"), Error);
  T c = T::ones({2});
  CHECK_THROWS_WITH_AS(sum(c).backward(), doctest::Contains("does not require grad"), Error);
}

TEST_CASE("a deep graph is walked and destroyed without recursion") {
  T x = T::scalar(1.0);
  x.set_requires_grad();
  {
    T y = x;
    for (int i = 0; i < 100000; ++i) y = add_scalar(y, 1e-6);
    y.backward();
    CHECK(x.grad().item() == 1.0);
  }
  {
    T y = x;
    for (int i = 0; i < 100000; ++i) y = mul_scalar(y, 1.0);
  }  // destroyed without backward
}

TEST_CASE("thousands of training-like iterations leave no graph behind") {
  // Run under the sanitizer build, LeakSanitizer reports any node kept alive by a cycle.
  Rng rng(3);
  T W = T::randn({8, 4}, rng);
  W.set_requires_grad();
  const auto before = pool::stats();
  for (int step = 0; step < 3000; ++step) {
    T x = T::randn({5, 4}, rng);
    T loss = mean(tanh(linear(x, W)));
    loss.backward();
    NoGradGuard guard;
    for (int64_t i = 0; i < W.numel(); ++i) W.data()[i] -= 0.01 * W.grad_data()[i];
    W.zero_grad();
  }
  const auto after = pool::stats();
  // Buffers are reused from the pool, not drawn anew every step.
  CHECK(after.system_allocations - before.system_allocations < 100);
  CHECK(after.reuses - before.reuses > 3000);
}

TEST_CASE("the tensor pool holds at most twice the peak of live bytes, and a repeating loop faults nothing new") {
  const auto held_within_peak = [] {
    const pool::Stats s = pool::stats();
    return s.live_bytes + s.cached_bytes <= std::max(2 * s.peak_live_bytes, size_t(64) << 20);
  };
  // Shapes that keep changing (clips of every length): old sizes are given back.
  for (int64_t n = 100000; n < 20000000; n += 791911) {
    Storage<double> a(n), b(n / 2 + 1);
    CHECK(held_within_peak());
  }
  CHECK(held_within_peak());
  // Shapes that repeat (training steps): after the first pass every buffer comes from the pool.
  const auto step = [] {
    Storage<float> x(300000), y(120000), z(300000);
  };
  step();
  const size_t before = pool::stats().system_allocations;
  for (int i = 0; i < 10; ++i) step();
  CHECK(pool::stats().system_allocations == before);
  CHECK(held_within_peak());
}

TEST_CASE("results are identical for any thread count") {
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    Rng rng(9);
    Tensor<float> a = Tensor<float>::randn({300, 200}, rng), b = Tensor<float>::randn({200, 150}, rng);
    Tensor<float> w = Tensor<float>::randn({64, 150}, rng), gamma = Tensor<float>::ones({64}),
                  beta = Tensor<float>::zeros({64});
    a.set_requires_grad();
    w.set_requires_grad();
    Tensor<float> y = layer_norm(linear(gelu(matmul(a, b)), w), gamma, beta);
    Tensor<float> loss = mean(softmax(y));
    loss.backward();
    std::vector<float> out = y.to_vector(), ga = a.grad().to_vector(), gw = w.grad().to_vector();
    out.insert(out.end(), ga.begin(), ga.end());
    out.insert(out.end(), gw.begin(), gw.end());
    return out;
  };
  const int max_threads = omp_get_max_threads();
  std::vector<float> one = run(1), many = run(std::max(2, max_threads));
  omp_set_num_threads(max_threads);
  CHECK(one == many);
}

namespace {
// x^2 recorded with a backward that is wrong in the way `mode` says, to show that gradcheck fails.
enum class Broken { assigns, wrong_factor };
T broken_square(const T& x, Broken mode) {
  T out = T::empty(x.shape());
  for (int64_t i = 0; i < x.numel(); ++i) out.data()[i] = x.data()[i] * x.data()[i];
  record<double>(out, OpKind::mul, {&x}, [mode](Node<double>& o) {
    Node<double>& nx = *o.inputs[0];
    double* gx = nx.grad_data();
    for (int64_t i = 0; i < o.shape.numel(); ++i) {
      const double d = o.grad.data()[i] * 2 * nx.value.data()[i];
      if (mode == Broken::assigns)
        gx[i] = d;  // should be +=
      else
        gx[i] += 1.01 * d;
    }
  });
  return out;
}
}  // namespace

TEST_CASE("gradcheck fails on a backward that assigns or is slightly wrong") {
  Rng rng(1);
  for (Broken mode : {Broken::assigns, Broken::wrong_factor}) {
    auto result = testing::gradcheck([mode](const std::vector<T>& x) { return broken_square(x[0], mode); },
                                     {T::uniform({3, 2}, rng, 0.5, 1.0)});
    CHECK(!result.ok);
    CHECK(result.worst_error > 1e-3);
    CHECK(result.message.find("at input 0 element") != std::string::npos);
  }
}
