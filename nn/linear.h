#pragma once
// Basic layers: Linear, LayerNorm, Embedding, Dropout.
//
// Legend: [..] any leading axes; I input width, O output width, D feature width.

#include "nn/module.h"

namespace nn {

// y = x W^T + b: [.., I] -> [.., O]. Weight [O, I] and bias [O] start Kaiming-uniform
// (PyTorch's default: bound 1 / sqrt(I)).
template <typename T>
class Linear : public Module<T> {
 public:
  Linear(int64_t in, int64_t out, ag::Rng& rng, bool bias = true);
  Tensor<T> forward(const Tensor<T>& x) const { return ag::linear(x, weight, bias); }
  Tensor<T> weight, bias;  // bias undefined without one
};

// Normalises the last axis D, then scales and shifts: [.., D] -> [.., D]. weight ones, bias zeros.
template <typename T>
class LayerNorm : public Module<T> {
 public:
  explicit LayerNorm(int64_t d, double eps = 1e-5);
  Tensor<T> forward(const Tensor<T>& x) const { return ag::layer_norm(x, weight, bias, T(eps)); }
  Tensor<T> weight, bias;
  double eps;
};

// A table of N learned D-vectors: index of shape [..] -> [.., D]. Starts Normal(0, 1).
template <typename T>
class Embedding : public Module<T> {
 public:
  Embedding(int64_t n, int64_t d, ag::Rng& rng);
  Tensor<T> forward(const ag::Index& index) const;
  Tensor<T> weight;
};

// Zeroes each element with probability p in train mode and scales the rest by 1 / (1 - p);
// the identity in eval mode. Its own seeded generator makes runs reproducible.
template <typename T>
class Dropout : public Module<T> {
 public:
  explicit Dropout(double p, uint64_t seed = 0);
  Tensor<T> forward(const Tensor<T>& x);
  double p;

 protected:
  void reseed_self(uint64_t seed) override { rng_ = ag::Rng(seed); }

 private:
  ag::Rng rng_;
};

}  // namespace nn
