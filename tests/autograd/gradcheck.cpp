#include "tests/autograd/gradcheck.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_set>

namespace ag::testing {

std::set<OpKind>& ops_seen_by_gradcheck() {
  static std::set<OpKind> seen;
  return seen;
}

std::vector<std::pair<std::string, std::function<void()>>>& gradcheck_cases() {
  static std::vector<std::pair<std::string, std::function<void()>>> cases;
  return cases;
}

RegisterCase::RegisterCase(const char* name, std::function<void()> run) {
  gradcheck_cases().emplace_back(name, std::move(run));
}

namespace {

void note_ops(const Tensor<double>& out) {
  std::vector<Node<double>*> stack{&out.node()};
  std::unordered_set<Node<double>*> visited{&out.node()};
  while (!stack.empty()) {
    Node<double>* n = stack.back();
    stack.pop_back();
    ops_seen_by_gradcheck().insert(n->op);
    for (auto& in : n->inputs)
      if (visited.insert(in.get()).second) stack.push_back(in.get());
  }
}

// sum(f(xs) * g), without recording a graph.
double weighted_output(const Fn& f, const std::vector<Tensor<double>>& xs, const Tensor<double>& g) {
  NoGradGuard no_grad;
  Tensor<double> out = f(xs);
  double total = 0;
  for (int64_t i = 0; i < out.numel(); ++i) total += out.data()[i] * g.data()[i];
  return total;
}

}  // namespace

GradCheckResult gradcheck(const Fn& f, const std::vector<Tensor<double>>& inputs_in, const GradCheckOptions& options) {
  constexpr double kSentinel = 0.375;
  std::vector<Tensor<double>> inputs;
  for (const Tensor<double>& x : inputs_in) {
    Tensor<double> leaf = x.detach();
    leaf.set_requires_grad();
    std::fill_n(leaf.grad_data(), leaf.numel(), kSentinel);
    inputs.push_back(leaf);
  }
  Tensor<double> out = f(inputs);
  note_ops(out);
  Rng rng(options.seed);
  Tensor<double> g = Tensor<double>::randn(out.shape(), rng);
  out.backward(g);

  GradCheckResult result;
  for (size_t k = 0; k < inputs.size(); ++k) {
    Tensor<double>& x = inputs[k];
    std::vector<int64_t> elements(x.numel());
    for (int64_t i = 0; i < x.numel(); ++i) elements[i] = i;
    if (options.max_elements >= 0 && options.max_elements < x.numel()) {
      for (int64_t i = 0; i < options.max_elements; ++i) std::swap(elements[i], elements[i + rng.below(x.numel() - i)]);
      elements.resize(options.max_elements);
    }
    for (int64_t i : elements) {
      const double saved = x.data()[i];
      x.data()[i] = saved + options.step;
      const double up = weighted_output(f, inputs, g);
      x.data()[i] = saved - options.step;
      const double down = weighted_output(f, inputs, g);
      x.data()[i] = saved;
      const double numeric = (up - down) / (2 * options.step);
      const double analytic = x.grad_data()[i] - kSentinel;
      const double error = std::abs(analytic - numeric) / std::max({1.0, std::abs(analytic), std::abs(numeric)});
      if (error > result.worst_error || result.worst_input < 0) {
        result.worst_error = error;
        result.worst_input = int(k);
        result.worst_element = i;
        result.analytic = analytic;
        result.numeric = numeric;
      }
    }
  }
  result.ok = result.worst_error <= options.tolerance;
  std::ostringstream os;
  os << "gradcheck: worst error " << result.worst_error << " (tolerance " << options.tolerance << ") at input "
     << result.worst_input << " element " << result.worst_element << ": analytic " << result.analytic << ", numeric "
     << result.numeric;
  result.message = os.str();
  return result;
}

Shape random_shape(Rng& rng, int rank, int64_t lo, int64_t hi) {
  std::vector<int64_t> dims(rank);
  for (int64_t& d : dims) d = lo + int64_t(rng.below(uint64_t(hi - lo + 1)));
  return Shape(dims);
}

Tensor<double> random_tensor(const Shape& shape, Rng& rng, double lo, double hi) {
  return Tensor<double>::uniform(shape, rng, lo, hi);
}

Tensor<double> random_away_from_zero(const Shape& shape, Rng& rng, double gap) {
  Tensor<double> t = Tensor<double>::empty(shape);
  for (int64_t i = 0; i < t.numel(); ++i) {
    const double u = rng.uniform(-1, 1);
    t.data()[i] = (u < 0 ? -1 : 1) * (gap + std::abs(u));
  }
  return t;
}

Tensor<double> random_distinct(const Shape& shape, Rng& rng) {
  // A random permutation of evenly spaced values, 0.01 apart.
  std::vector<double> values(shape.numel());
  for (size_t i = 0; i < values.size(); ++i) values[i] = -1 + 0.01 * double(i);
  for (size_t i = values.size(); i > 1; --i) std::swap(values[i - 1], values[rng.below(i)]);
  return Tensor<double>::from_values(shape, values);
}

}  // namespace ag::testing
