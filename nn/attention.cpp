#include "nn/attention.h"

#include <cmath>
#include <limits>

#include "nn/init.h"

namespace nn {

ag::Mask alignment_mask(int64_t length, int64_t prefix) {
  std::vector<uint8_t> blocked(length * length);
  for (int64_t i = 0; i < length; ++i)
    for (int64_t j = 0; j < length; ++j) blocked[i * length + j] = !(j < prefix || j == i);
  return ag::Mask(ag::Shape{length, length}, blocked);
}

ag::Mask released_alignment_mask(int64_t length) {
  std::vector<uint8_t> blocked(length * length);
  for (int64_t i = 0; i < length; ++i)
    for (int64_t j = 0; j < length; ++j) blocked[i * length + j] = !(i == 0 || j == i);
  return ag::Mask(ag::Shape{length, length}, blocked);
}

template <typename T>
MultiheadAttention<T>::MultiheadAttention(int64_t d_, int64_t heads_, ag::Rng& rng, double dropout, uint64_t seed)
    : d(d_), heads(heads_), out_proj(d_, d_, rng), dropout_(dropout, seed) {
  AG_CHECK(heads > 0 && d % heads == 0, "MultiheadAttention: width ", d, " is not divisible by ", heads, " heads");
  in_proj_weight = uniform_init<T>({3 * d, d}, xavier_uniform_bound(d, 3 * d), rng);
  in_proj_bias = Tensor<T>::zeros({3 * d});
  std::fill_n(out_proj.bias.data(), d, T(0));
  this->register_parameter("in_proj_weight", &in_proj_weight);
  this->register_parameter("in_proj_bias", &in_proj_bias);
  this->register_module("out_proj", &out_proj);
  this->register_module("dropout", &dropout_);
}

namespace {

// All masks combined into one blocked-pairs mask of shape [B or 1, 1, Lq, Lk].
ag::Mask combine_masks(const AttentionMasks& m, int64_t B, int64_t Lq, int64_t Lk) {
  const int64_t b_dim = m.key_padding_mask ? B : 1;
  if (m.attn_mask)
    AG_CHECK(m.attn_mask->shape == ag::Shape({Lq, Lk}), "MultiheadAttention: attn_mask of shape ", m.attn_mask->shape,
             " for ", Lq, " queries and ", Lk, " keys (expected [", Lq, ", ", Lk, "])");
  if (m.key_padding_mask)
    AG_CHECK(m.key_padding_mask->shape == ag::Shape({B, Lk}), "MultiheadAttention: key_padding_mask of shape ",
             m.key_padding_mask->shape, " (expected [", B, ", ", Lk, "])");
  std::vector<uint8_t> blocked(b_dim * Lq * Lk, 0);
  for (int64_t b = 0; b < b_dim; ++b)
    for (int64_t i = 0; i < Lq; ++i) {
      bool any_open = false;
      for (int64_t j = 0; j < Lk; ++j) {
        uint8_t& x = blocked[(b * Lq + i) * Lk + j];
        x = (m.attn_mask && m.attn_mask->values[i * Lk + j]) ||
            (m.key_padding_mask && m.key_padding_mask->values[b * Lk + j]) || (m.causal && j > i);
        any_open = any_open || !x;
      }
      AG_CHECK(any_open, "MultiheadAttention: every key is masked for query ", i, " of batch ", b);
    }
  return ag::Mask(ag::Shape{b_dim, 1, Lq, Lk}, blocked);
}

}  // namespace

template <typename T>
Tensor<T> MultiheadAttention<T>::forward(const Tensor<T>& query, const Tensor<T>& key, const Tensor<T>& value,
                                         const AttentionMasks& masks) {
  AG_CHECK(query.rank() == 3 && query.dim(2) == d, "MultiheadAttention: query of shape ", query.shape(),
           " (expected [B, L, ", d, "])");
  AG_CHECK(key.shape() == value.shape() && key.rank() == 3 && key.dim(0) == query.dim(0) && key.dim(2) == d,
           "MultiheadAttention: key ", key.shape(), " and value ", value.shape(), " do not fit query ", query.shape());
  const int64_t B = query.dim(0), Lq = query.dim(1), Lk = key.dim(1), dh = d / heads;
  auto project = [&](const Tensor<T>& x, int64_t part) {
    return ag::linear(x, ag::slice(in_proj_weight, 0, part * d, (part + 1) * d),
                      ag::slice(in_proj_bias, 0, part * d, (part + 1) * d));
  };
  // [B, L, d] -> [B, H, L, dh] (keys straight to [B, H, dh, Lk] for the score product).
  Tensor<T> q = ag::permute(ag::reshape(project(query, 0), {B, Lq, heads, dh}), {0, 2, 1, 3});
  Tensor<T> kt = ag::permute(ag::reshape(project(key, 1), {B, Lk, heads, dh}), {0, 2, 3, 1});
  Tensor<T> v = ag::permute(ag::reshape(project(value, 2), {B, Lk, heads, dh}), {0, 2, 1, 3});
  Tensor<T> scores = ag::mul_scalar(ag::matmul(q, kt), T(1 / std::sqrt(double(dh))));
  if (masks.attn_mask || masks.key_padding_mask || masks.causal)
    scores = ag::masked_fill(scores, combine_masks(masks, B, Lq, Lk), -std::numeric_limits<T>::infinity());
  Tensor<T> weights = dropout_.forward(ag::softmax(scores));
  Tensor<T> out = ag::reshape(ag::permute(ag::matmul(weights, v), {0, 2, 1, 3}), {B, Lq, d});
  return out_proj.forward(out);
}

template class MultiheadAttention<float>;
template class MultiheadAttention<double>;

}  // namespace nn
