#pragma once
// A finite-difference gradient checker for autograd ops, layers and losses (double precision).
//
// gradcheck(f, inputs) evaluates out = f(inputs), draws a random upstream gradient g, and
// compares the analytic gradient of sum(out * g) with central differences, element by element.
// Input gradients are pre-filled with a sentinel, so a backward that assigns where it should
// accumulate is caught. The error of an element is |a - n| / max(1, |a|, |n|) (absolute for
// small values, relative for large ones); the worst element is reported with its index.

#include <functional>
#include <set>
#include <string>
#include <vector>

#include "autograd/ops.h"

namespace ag::testing {

using Fn = std::function<Tensor<double>(const std::vector<Tensor<double>>&)>;

struct GradCheckOptions {
  double step = 1e-6;
  double tolerance = 1e-6;
  uint64_t seed = 7;          // of the upstream gradient and of the element sample
  int64_t max_elements = -1;  // per input: check a random sample of this many (-1: all)
};

struct GradCheckResult {
  bool ok = true;
  double worst_error = 0;
  int worst_input = -1;
  int64_t worst_element = -1;
  double analytic = 0, numeric = 0;
  std::string message;  // describes the worst element
};

GradCheckResult gradcheck(const Fn& f, const std::vector<Tensor<double>>& inputs, const GradCheckOptions& options = {});

// Every op kind seen in a graph checked by gradcheck since the last clear (for the coverage test).
std::set<OpKind>& ops_seen_by_gradcheck();

// Registry of the per-op gradient-check cases (GRADCHECK_OP below), by op name.
std::vector<std::pair<std::string, std::function<void()>>>& gradcheck_cases();
struct RegisterCase {
  RegisterCase(const char* name, std::function<void()> run);
};

// Random test data.
Shape random_shape(Rng& rng, int rank, int64_t lo = 1, int64_t hi = 4);
Tensor<double> random_tensor(const Shape& shape, Rng& rng, double lo = -1, double hi = 1);
// Values at least `gap` away from 0 (for ops with a kink there: abs, relu, ...).
Tensor<double> random_away_from_zero(const Shape& shape, Rng& rng, double gap = 0.1);
// Distinct values spaced well above the finite-difference step (for max and min).
Tensor<double> random_distinct(const Shape& shape, Rng& rng);

}  // namespace ag::testing

// GRADCHECK_OP(add) { ... } defines the gradient-check case of op `add`: a doctest test case
// named "gradcheck add" that ctest lists on its own, and an entry of the registry that the
// coverage test runs to see that the case really puts op `add` through gradcheck.
#define GRADCHECK_OP(op)                                                                \
  static void gradcheck_case_##op();                                                    \
  static ::ag::testing::RegisterCase gradcheck_register_##op(#op, gradcheck_case_##op); \
  TEST_CASE("gradcheck " #op) { gradcheck_case_##op(); }                                \
  static void gradcheck_case_##op()

// Runs gradcheck and fails the current doctest case with the worst element when it fails.
#define CHECK_GRADIENTS(f, ...)                                       \
  do {                                                                \
    auto gradcheck_result = ::ag::testing::gradcheck(f, __VA_ARGS__); \
    INFO(gradcheck_result.message);                                   \
    CHECK(gradcheck_result.ok);                                       \
  } while (0)
