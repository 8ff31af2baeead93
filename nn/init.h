#pragma once
// Seeded parameter initialisation with PyTorch's default distributions.

#include "autograd/tensor.h"

namespace nn {

// Uniform(-bound, bound).
template <typename T>
ag::Tensor<T> uniform_init(const ag::Shape& shape, double bound, ag::Rng& rng) {
  return ag::Tensor<T>::uniform(shape, rng, T(-bound), T(bound));
}

// PyTorch's default for Linear and Conv weights, kaiming_uniform_(a = sqrt(5)): the bound is
// gain * sqrt(3 / fan_in) with gain sqrt(2 / (1 + a^2)), which is 1 / sqrt(fan_in). Their biases
// use the same bound.
inline double kaiming_uniform_bound(int64_t fan_in) { return fan_in > 0 ? 1.0 / std::sqrt(double(fan_in)) : 0.0; }

// xavier_uniform_: bound sqrt(6 / (fan_in + fan_out)) (PyTorch's attention in_proj_weight).
inline double xavier_uniform_bound(int64_t fan_in, int64_t fan_out) {
  return std::sqrt(6.0 / double(fan_in + fan_out));
}

}  // namespace nn
