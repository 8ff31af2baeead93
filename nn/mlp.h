#pragma once
// MLP and the PointNet encoder.
//
// Legend: [..] any leading axes, P points per set, I input width, D output width.

#include <memory>

#include "nn/activation.h"
#include "nn/linear.h"

namespace nn {

// Linear layers of widths {I, h1, .., D} with the activation after every layer but the last
// (and after the last too when activate_last). Children are named "0", "1", ...
template <typename T>
class MLP : public Module<T> {
 public:
  MLP(const std::vector<int64_t>& widths, Activation activation, ag::Rng& rng, bool activate_last = false);
  Tensor<T> forward(const Tensor<T>& x) const;
  int64_t out_width() const { return layers_.back()->weight.dim(0); }

 private:
  std::vector<std::unique_ptr<Linear<T>>> layers_;
  Activation activation_;
  bool activate_last_;
};

// The released code's MLP (torchvision.ops.MLP with LayerNorm): widths {I, h1, .., D}; every layer
// but the last is Linear -> LayerNorm -> ReLU -> Dropout, the last Linear -> Dropout. Children
// are named "0", "1", ... (the linear layers), "norm0", ... and "dropout0", ...
template <typename T>
class NormMLP : public Module<T> {
 public:
  NormMLP(const std::vector<int64_t>& widths, double dropout, ag::Rng& rng);
  Tensor<T> forward(const Tensor<T>& x);

 private:
  std::vector<std::unique_ptr<Linear<T>>> layers_;
  std::vector<std::unique_ptr<LayerNorm<T>>> norms_;
  std::vector<std::unique_ptr<Dropout<T>>> dropouts_;
};

// PointNet without T-Net: a shared per-point MLP (`depth` layers of width `width`, activation
// after each) and a max-pool over the points: [.., P, I] -> [.., width]. With a validity mask
// [.., P] (1 = valid) invalid points never win the max, and a set with no valid point pools to
// zeros. The child is named "mlp".
template <typename T>
class PointNet : public Module<T> {
 public:
  PointNet(int64_t in, int64_t width, int depth, ag::Rng& rng, Activation activation = Activation::relu);
  Tensor<T> forward(const Tensor<T>& points, const ag::Mask* valid = nullptr) const;
  int64_t out_width() const { return mlp_.out_width(); }

 private:
  MLP<T> mlp_;
};

// Max over the point axis -2 of [.., P, D] with a validity mask [.., P]: [.., D]; sets without
// a valid point give zeros. The masked max-pool of PointNet, on its own for tests.
template <typename T>
Tensor<T> masked_max_pool(const Tensor<T>& features, const ag::Mask& valid);

}  // namespace nn
