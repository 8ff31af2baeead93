#include "nn/mlp.h"

#include <limits>

namespace nn {

template <typename T>
MLP<T>::MLP(const std::vector<int64_t>& widths, Activation activation, ag::Rng& rng, bool activate_last)
    : activation_(activation), activate_last_(activate_last) {
  AG_CHECK(widths.size() >= 2, "MLP: needs at least an input and an output width, got ", widths.size(), " widths");
  for (size_t i = 0; i + 1 < widths.size(); ++i) {
    layers_.push_back(std::make_unique<Linear<T>>(widths[i], widths[i + 1], rng));
    this->register_module(std::to_string(i), layers_.back().get());
  }
}

template <typename T>
Tensor<T> MLP<T>::forward(const Tensor<T>& x) const {
  Tensor<T> h = x;
  for (size_t i = 0; i < layers_.size(); ++i) {
    h = layers_[i]->forward(h);
    if (i + 1 < layers_.size() || activate_last_) h = activate(h, activation_);
  }
  return h;
}

template <typename T>
NormMLP<T>::NormMLP(const std::vector<int64_t>& widths, double dropout, ag::Rng& rng) {
  AG_CHECK(widths.size() >= 2, "NormMLP: needs at least an input and an output width, got ", widths.size(), " widths");
  for (size_t i = 0; i + 1 < widths.size(); ++i) {
    layers_.push_back(std::make_unique<Linear<T>>(widths[i], widths[i + 1], rng));
    this->register_module(std::to_string(i), layers_.back().get());
    if (i + 2 < widths.size()) {
      norms_.push_back(std::make_unique<LayerNorm<T>>(widths[i + 1]));
      this->register_module("norm" + std::to_string(i), norms_.back().get());
    }
    dropouts_.push_back(std::make_unique<Dropout<T>>(dropout));
    this->register_module("dropout" + std::to_string(i), dropouts_.back().get());
  }
}

template <typename T>
Tensor<T> NormMLP<T>::forward(const Tensor<T>& x) {
  Tensor<T> h = x;
  for (size_t i = 0; i < layers_.size(); ++i) {
    h = layers_[i]->forward(h);
    if (i < norms_.size()) h = activate(norms_[i]->forward(h), Activation::relu);
    h = dropouts_[i]->forward(h);
  }
  return h;
}

template <typename T>
PointNet<T>::PointNet(int64_t in, int64_t width, int depth, ag::Rng& rng, Activation activation)
    : mlp_(
          [&] {
            AG_CHECK(depth >= 1, "PointNet: depth must be at least 1, got ", depth);
            std::vector<int64_t> widths{in};
            for (int i = 0; i < depth; ++i) widths.push_back(width);
            return widths;
          }(),
          activation, rng, /*activate_last=*/true) {
  this->register_module("mlp", &mlp_);
}

template <typename T>
Tensor<T> masked_max_pool(const Tensor<T>& features, const ag::Mask& valid) {
  const ag::Shape& s = features.shape();
  AG_CHECK(s.rank() >= 2, "masked_max_pool: features need rank 2 or more, got ", s);
  std::vector<int64_t> set_dims = s.dims();
  set_dims.pop_back();  // [.., P]
  AG_CHECK(valid.shape == ag::Shape(set_dims), "masked_max_pool: mask of shape ", valid.shape,
           " does not fit features ", s);
  // Invalid points are pushed to the lowest value so they never win; sets with no valid point
  // are then replaced by zeros.
  std::vector<int64_t> mask_dims = set_dims;
  mask_dims.push_back(1);
  std::vector<uint8_t> invalid(valid.values.size());
  for (size_t i = 0; i < invalid.size(); ++i) invalid[i] = !valid.values[i];
  Tensor<T> filled =
      ag::masked_fill(features, ag::Mask(ag::Shape(mask_dims), invalid), std::numeric_limits<T>::lowest());
  Tensor<T> pooled = ag::max(filled, -2);
  const int64_t P = s[s.rank() - 2], sets = P ? int64_t(valid.values.size()) / P : 0;
  std::vector<uint8_t> any(sets, 0);
  for (int64_t k = 0; k < sets; ++k)
    for (int64_t p = 0; p < P; ++p) any[k] |= valid.values[k * P + p];
  std::vector<int64_t> any_dims(set_dims.begin(), set_dims.end() - 1);
  any_dims.push_back(1);
  return ag::where(ag::Mask(ag::Shape(any_dims), any), pooled, Tensor<T>::zeros({1}));
}

template <typename T>
Tensor<T> PointNet<T>::forward(const Tensor<T>& points, const ag::Mask* valid) const {
  Tensor<T> h = mlp_.forward(points);
  return valid ? masked_max_pool(h, *valid) : ag::max(h, -2);
}

#define NN_INSTANTIATE(T)     \
  template class MLP<T>;      \
  template class NormMLP<T>;  \
  template class PointNet<T>; \
  template Tensor<T> masked_max_pool(const Tensor<T>&, const ag::Mask&);
NN_INSTANTIATE(float)
NN_INSTANTIATE(double)

}  // namespace nn
