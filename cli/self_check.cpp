#include "cli/self_check.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <iostream>

#include "autograd/ops.h"

namespace meshret::cli {
namespace {

using ag::Tensor;

// d/dx sum(x^3) = 3 x^2 at known points.
bool check_known_gradient(std::ostream& out) {
  Tensor<double> x = Tensor<double>::from_values({3}, {1, -2, 0.5});
  x.set_requires_grad();
  ag::sum(ag::pow(x, 3.0)).backward();
  const std::vector<double> want{3, 12, 0.75}, got = x.grad().to_vector();
  double worst = 0;
  for (int i = 0; i < 3; ++i) worst = std::max(worst, std::abs(got[i] - want[i]));
  const bool ok = worst < 1e-12;
  out << "  gradient of sum(x^3) at (1, -2, 0.5): error " << worst << (ok ? "  ok\n" : "  FAILED\n");
  return ok;
}

// Fits y = sin(2x) on [-1, 1] with a 1-32-32-1 tanh network and plain gradient descent with
// momentum; returns the (first, last) loss.
std::pair<float, float> fit_sine(int steps) {
  ag::Rng rng(2024);
  auto param = [&](ag::Shape s, float scale) {
    Tensor<float> p = Tensor<float>::uniform(s, rng, -scale, scale);
    p.set_requires_grad();
    return p;
  };
  std::vector<Tensor<float>> params{param({32, 1}, 1.0f), param({32}, 1.0f),     param({32, 32}, 0.18f),
                                    param({32}, 0.18f),   param({1, 32}, 0.18f), param({1}, 0.18f)};
  std::vector<std::vector<float>> velocity;
  for (auto& p : params) velocity.emplace_back(p.numel(), 0.0f);
  Tensor<float> x = Tensor<float>::empty({64, 1}), y = Tensor<float>::empty({64, 1});
  for (int i = 0; i < 64; ++i) {
    x.data()[i] = -1.0f + 2.0f * float(i) / 63.0f;
    y.data()[i] = std::sin(2.0f * x.data()[i]);
  }
  float first = 0, last = 0;
  for (int step = 0; step < steps; ++step) {
    Tensor<float> h = ag::tanh(ag::linear(x, params[0], params[1]));
    h = ag::tanh(ag::linear(h, params[2], params[3]));
    Tensor<float> diff = ag::sub(ag::linear(h, params[4], params[5]), y);
    Tensor<float> loss = ag::mean(ag::mul(diff, diff));
    loss.backward();
    (step == 0 ? first : last) = loss.item();
    ag::NoGradGuard no_grad;
    for (size_t k = 0; k < params.size(); ++k) {
      float* w = params[k].data();
      const float* g = params[k].grad_data();
      for (int64_t i = 0; i < params[k].numel(); ++i) {
        velocity[k][i] = 0.9f * velocity[k][i] - 0.05f * g[i];
        w[i] += velocity[k][i];
      }
      params[k].zero_grad();
    }
  }
  return {first, last};
}

}  // namespace

int run_self_check(std::ostream& out) {
  out << "meshret self-check\n";
  bool ok = check_known_gradient(out);
  const auto start = std::chrono::steady_clock::now();
  const auto [first, last] = fit_sine(1500);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const bool fitted = last < first * 0.05f;
  out << "  fit sin(2x) with a 1-32-32-1 network, 1500 steps: loss " << first << " -> " << last << " in " << seconds
      << " s" << (fitted ? "  ok\n" : "  FAILED (the loss should fall below 5 % of its start)\n");
  const auto [first2, last2] = fit_sine(1500);
  const bool same = first2 == first && last2 == last;
  out << "  the same run again gives the same losses" << (same ? "  ok\n" : "  FAILED (not deterministic)\n");
  ok = ok && fitted && same;
  out << (ok ? "self-check passed\n" : "self-check FAILED\n");
  return ok ? 0 : 1;
}

int run_self_check_command(int argc, char** argv) {
  if (argc > 1 && (!std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h"))) {
    std::cout << "usage: meshret self-check\n\nRuns a short check of this build (under a minute) and prints what "
                 "it checked; exit code 0 when it passed.\n";
    return 0;
  }
  return run_self_check(std::cout);
}

}  // namespace meshret::cli
