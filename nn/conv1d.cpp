#include "nn/conv1d.h"

#include "nn/init.h"

namespace nn {

template <typename T>
Conv1d<T>::Conv1d(int64_t in, int64_t out, int64_t k, ag::Rng& rng, int64_t s, int64_t p)
    : in_channels(in), out_channels(out), kernel(k), stride(s), padding(p) {
  AG_CHECK(in > 0 && out > 0 && k > 0 && s > 0 && p >= 0, "Conv1d: bad configuration in ", in, " out ", out, " kernel ",
           k, " stride ", s, " padding ", p);
  const double bound = kaiming_uniform_bound(in * k);
  weight = uniform_init<T>({out, in, k}, bound, rng);
  bias = uniform_init<T>({out}, bound, rng);
  this->register_parameter("weight", &weight);
  this->register_parameter("bias", &bias);
}

template <typename T>
Tensor<T> Conv1d<T>::forward(const Tensor<T>& x) const {
  AG_CHECK(x.rank() == 3 && x.dim(1) == in_channels, "Conv1d: input of shape ", x.shape(), " (expected [B, ",
           in_channels, ", L])");
  const int64_t B = x.dim(0), L = x.dim(2), Lo = out_length(L);
  AG_CHECK(Lo >= 1, "Conv1d: input length ", L, " is shorter than the kernel ", kernel, " (padding ", padding, ")");
  Tensor<T> padded = x;
  if (padding > 0) {
    Tensor<T> zeros = Tensor<T>::zeros({B, in_channels, padding});
    padded = ag::concat<T>({zeros, x, zeros}, 2);
  }
  // im2col: the time index of tap j of output step t is t * stride + j.
  std::vector<int64_t> taps;
  for (int64_t t = 0; t < Lo; ++t)
    for (int64_t j = 0; j < kernel; ++j) taps.push_back(t * stride + j);
  Tensor<T> cols = ag::index_select(padded, 2, ag::Index(taps));  // [B, C_in, Lo * k]
  cols = ag::reshape(ag::permute(ag::reshape(cols, {B, in_channels, Lo, kernel}), {0, 2, 1, 3}),
                     {B, Lo, in_channels * kernel});                                                // [B, Lo, C_in * k]
  Tensor<T> y = ag::linear(cols, ag::reshape(weight, {out_channels, in_channels * kernel}), bias);  // [B, Lo, C_out]
  return ag::permute(y, {0, 2, 1});
}

template <typename T>
TemporalDiscriminator<T>::TemporalDiscriminator(int64_t features, const std::vector<int64_t>& channels, ag::Rng& rng) {
  AG_CHECK(!channels.empty(), "TemporalDiscriminator: needs at least one convolution");
  int64_t in = features;
  for (size_t i = 0; i < channels.size(); ++i) {
    convs_.push_back(std::make_unique<Conv1d<T>>(in, channels[i], 3, rng, 1, 1));
    this->register_module("convs." + std::to_string(i), convs_.back().get());
    in = channels[i];
  }
  head_ = std::make_unique<Conv1d<T>>(in, 1, 1, rng);
  this->register_module("head", head_.get());
}

template <typename T>
Tensor<T> TemporalDiscriminator<T>::forward(const Tensor<T>& sequence) const {
  AG_CHECK(sequence.rank() == 3, "TemporalDiscriminator: input of shape ", sequence.shape(), " (expected [B, T, F])");
  Tensor<T> h = ag::permute(sequence, {0, 2, 1});  // [B, F, T]
  for (auto& conv : convs_) h = ag::leaky_relu(conv->forward(h), T(0.2));
  const Tensor<T> scores = head_->forward(h);  // [B, 1, T]
  return ag::reshape(scores, {scores.dim(0), scores.dim(2)});
}

template class Conv1d<float>;
template class Conv1d<double>;
template class TemporalDiscriminator<float>;
template class TemporalDiscriminator<double>;

}  // namespace nn
