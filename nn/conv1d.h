#pragma once
// Conv1d over time (PyTorch's nn.Conv1d layout) and the temporal discriminator built from it.
//
// Legend: B batch, C channels, L input length, Lo = (L + 2 padding - kernel) / stride + 1.

#include <memory>

#include "nn/activation.h"
#include "nn/linear.h"

namespace nn {

// [B, C_in, L] -> [B, C_out, Lo], zero padding on both ends. weight [C_out, C_in, kernel] and
// bias [C_out] start Kaiming-uniform (bound 1 / sqrt(C_in * kernel)), as PyTorch's.
template <typename T>
class Conv1d : public Module<T> {
 public:
  Conv1d(int64_t in_channels, int64_t out_channels, int64_t kernel, ag::Rng& rng, int64_t stride = 1,
         int64_t padding = 0);
  Tensor<T> forward(const Tensor<T>& x) const;
  int64_t out_length(int64_t length) const { return (length + 2 * padding - kernel) / stride + 1; }
  Tensor<T> weight, bias;
  int64_t in_channels, out_channels, kernel, stride, padding;
};

// Scores rotation sequences as real or generated, frame by frame, as the authors' released
// discriminator does (docs/DESIGN.md section 6): [B, T, F] (F features per frame, e.g. 22 joints x
// 6-D) -> [B, T], one score (logit) per frame. A stack of Conv1d (kernel 3, stride 1, padding 1,
// so each frame sees its neighbours; LeakyReLU 0.2), then a kernel-1 Conv1d to one channel. The
// released one also has BatchNorm and input dropout; this one has neither (no batch statistics
// to carry between training and inference). Children "convs.N" and "head".
template <typename T>
class TemporalDiscriminator : public Module<T> {
 public:
  TemporalDiscriminator(int64_t features, const std::vector<int64_t>& channels, ag::Rng& rng);
  Tensor<T> forward(const Tensor<T>& sequence) const;

 private:
  std::vector<std::unique_ptr<Conv1d<T>>> convs_;
  std::unique_ptr<Conv1d<T>> head_;
};

}  // namespace nn
