// Optimisers, clipping and schedules on cases whose answer is known by hand.
#include <doctest/doctest.h>

#include <cmath>

#include "nn/linear.h"
#include "nn/optim.h"

using namespace nn;
using P = std::vector<std::pair<std::string, Tensor<double>*>>;

TEST_CASE("Adam: the first steps by hand") {
  Tensor<double> w = Tensor<double>::from_values({2}, {1.0, -2.0});
  w.set_requires_grad();
  Adam<double> adam({{"w", &w}}, AdamOptions{.lr = 0.1});
  // Step 1: m = 0.1 g, v = 0.001 g^2, m_hat = g, v_hat = g^2: p -= lr * g / (|g| + eps).
  std::fill_n(w.grad_data(), 2, 0.0);
  w.grad_data()[0] = 4.0, w.grad_data()[1] = -0.5;
  adam.step();
  CHECK(w.data()[0] == doctest::Approx(1.0 - 0.1 * 4.0 / (4.0 + 1e-8)).epsilon(1e-12));
  CHECK(w.data()[1] == doctest::Approx(-2.0 + 0.1 * 0.5 / (0.5 + 1e-8)).epsilon(1e-12));
  // Step 2 with gradient g2: m = 0.9 m1 + 0.1 g2, v = 0.999 v1 + 0.001 g2^2, corrected by
  // 1 - 0.9^2 and 1 - 0.999^2.
  const double g1 = 4.0, g2 = 1.0, p1 = w.data()[0];
  w.grad_data()[0] = g2, w.grad_data()[1] = 0.0;
  adam.step();
  const double m = 0.9 * 0.1 * g1 + 0.1 * g2, v = 0.999 * 0.001 * g1 * g1 + 0.001 * g2 * g2;
  const double want = p1 - 0.1 / (1 - 0.81) * m / (std::sqrt(v) / std::sqrt(1 - 0.999 * 0.999) + 1e-8);
  CHECK(w.data()[0] == doctest::Approx(want).epsilon(1e-12));
}

TEST_CASE("Adam with L2 and AdamW with decoupled decay differ as PyTorch's do") {
  auto run = [](const AdamOptions& o) {
    Tensor<double> w = Tensor<double>::from_values({1}, {2.0});
    w.set_requires_grad();
    Adam<double> adam({{"w", &w}}, o);
    w.grad_data()[0] = 0.0;
    adam.step();
    return w.data()[0];
  };
  // Zero gradient: Adam's L2 term makes the gradient 0.5 * 2 = 1 (a full lr step); AdamW only
  // shrinks the weight by lr * wd and takes no step.
  CHECK(run(AdamOptions{.lr = 0.1, .weight_decay = 0.5}) == doctest::Approx(2.0 - 0.1).epsilon(1e-9));
  CHECK(run(AdamOptions::adamw(0.1, 0.5)) == doctest::Approx(2.0 * (1 - 0.05)).epsilon(1e-12));
}

TEST_CASE("Adam skips parameters without a gradient, and minimises a quadratic") {
  Tensor<double> a = Tensor<double>::from_values({3}, {3, -1, 2}), b = Tensor<double>::from_values({1}, {7});
  a.set_requires_grad();
  b.set_requires_grad();
  Adam<double> adam({{"a", &a}, {"b", &b}}, AdamOptions{.lr = 0.05});
  for (int step = 0; step < 500; ++step) {
    Tensor<double> loss = ag::sum(ag::mul(a, a));  // b takes no part
    loss.backward();
    adam.step();
    adam.zero_grad();
  }
  for (double v : a.to_vector()) CHECK(std::abs(v) < 0.05);
  CHECK(b.data()[0] == 7);
}

TEST_CASE("gradient-norm clipping") {
  Tensor<double> a = Tensor<double>::zeros({2}), b = Tensor<double>::zeros({1});
  a.set_requires_grad();
  b.set_requires_grad();
  a.grad_data()[0] = 3, a.grad_data()[1] = 0, b.grad_data()[0] = 4;  // joint norm 5
  P params{{"a", &a}, {"b", &b}};
  CHECK(clip_grad_norm(params, 10.0) == doctest::Approx(5));
  CHECK(a.grad_data()[0] == 3);  // below the limit: unchanged
  CHECK(clip_grad_norm(params, 1.0) == doctest::Approx(5));
  CHECK(a.grad_data()[0] == doctest::Approx(3.0 / (5 + 1e-6)));
  CHECK(b.grad_data()[0] == doctest::Approx(4.0 / (5 + 1e-6)));
}

TEST_CASE("learning-rate schedules") {
  LrSchedule constant{.base_lr = 0.01};
  CHECK(constant.lr_at(0) == 0.01);
  CHECK(constant.lr_at(1000) == 0.01);
  LrSchedule warm{.kind = LrSchedule::Kind::warmup, .base_lr = 1.0, .warmup_steps = 4};
  CHECK(warm.lr_at(0) == 0.25);
  CHECK(warm.lr_at(3) == 1.0);
  CHECK(warm.lr_at(100) == 1.0);
  LrSchedule cosine{
      .kind = LrSchedule::Kind::cosine, .base_lr = 1.0, .warmup_steps = 0, .total_steps = 100, .min_lr = 0.1};
  CHECK(cosine.lr_at(0) == doctest::Approx(1.0));
  CHECK(cosine.lr_at(50) == doctest::Approx(0.55));
  CHECK(cosine.lr_at(100) == doctest::Approx(0.1));
  CHECK(cosine.lr_at(500) == doctest::Approx(0.1));
}
