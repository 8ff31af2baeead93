#include "nn/transformer.h"

#include <cmath>

namespace nn {

template <typename T>
TransformerEncoderLayer<T>::TransformerEncoderLayer(const TransformerConfig& c, ag::Rng& rng)
    : self_attn(c.d, c.heads, rng, c.dropout, c.dropout_seed),
      linear1(c.d, c.ff, rng),
      linear2(c.ff, c.d, rng),
      norm1(c.d),
      norm2(c.d),
      dropout_(c.dropout, c.dropout_seed + 1),
      dropout1_(c.dropout, c.dropout_seed + 2),
      dropout2_(c.dropout, c.dropout_seed + 3),
      activation_(c.activation) {
  this->register_module("self_attn", &self_attn);
  this->register_module("linear1", &linear1);
  this->register_module("dropout", &dropout_);
  this->register_module("linear2", &linear2);
  this->register_module("norm1", &norm1);
  this->register_module("norm2", &norm2);
  this->register_module("dropout1", &dropout1_);
  this->register_module("dropout2", &dropout2_);
}

template <typename T>
Tensor<T> TransformerEncoderLayer<T>::forward(const Tensor<T>& x_in, const AttentionMasks& masks) {
  Tensor<T> x = norm1.forward(ag::add(x_in, dropout1_.forward(self_attn.forward(x_in, x_in, x_in, masks))));
  Tensor<T> ff = linear2.forward(dropout_.forward(activate(linear1.forward(x), activation_)));
  return norm2.forward(ag::add(x, dropout2_.forward(ff)));
}

template <typename T>
TransformerDecoderLayer<T>::TransformerDecoderLayer(const TransformerConfig& c, ag::Rng& rng)
    : self_attn(c.d, c.heads, rng, c.dropout, c.dropout_seed),
      multihead_attn(c.d, c.heads, rng, c.dropout, c.dropout_seed + 1),
      linear1(c.d, c.ff, rng),
      linear2(c.ff, c.d, rng),
      norm1(c.d),
      norm2(c.d),
      norm3(c.d),
      dropout_(c.dropout, c.dropout_seed + 2),
      dropout1_(c.dropout, c.dropout_seed + 3),
      dropout2_(c.dropout, c.dropout_seed + 4),
      dropout3_(c.dropout, c.dropout_seed + 5),
      activation_(c.activation) {
  this->register_module("self_attn", &self_attn);
  this->register_module("multihead_attn", &multihead_attn);
  this->register_module("linear1", &linear1);
  this->register_module("dropout", &dropout_);
  this->register_module("linear2", &linear2);
  this->register_module("norm1", &norm1);
  this->register_module("norm2", &norm2);
  this->register_module("norm3", &norm3);
  this->register_module("dropout1", &dropout1_);
  this->register_module("dropout2", &dropout2_);
  this->register_module("dropout3", &dropout3_);
}

template <typename T>
Tensor<T> TransformerDecoderLayer<T>::forward(const Tensor<T>& x_in, const Tensor<T>& memory,
                                              const AttentionMasks& self_masks, const AttentionMasks& memory_masks) {
  Tensor<T> x = norm1.forward(ag::add(x_in, dropout1_.forward(self_attn.forward(x_in, x_in, x_in, self_masks))));
  x = norm2.forward(ag::add(x, dropout2_.forward(multihead_attn.forward(x, memory, memory, memory_masks))));
  Tensor<T> ff = linear2.forward(dropout_.forward(activate(linear1.forward(x), activation_)));
  return norm3.forward(ag::add(x, dropout3_.forward(ff)));
}

template <typename T>
TransformerEncoder<T>::TransformerEncoder(const TransformerConfig& c, int n, ag::Rng& rng) {
  for (int i = 0; i < n; ++i) {
    TransformerConfig ci = c;
    ci.dropout_seed = c.dropout_seed + 16 * uint64_t(i);
    layers.push_back(std::make_unique<TransformerEncoderLayer<T>>(ci, rng));
    this->register_module("layers." + std::to_string(i), layers.back().get());
  }
}

template <typename T>
Tensor<T> TransformerEncoder<T>::forward(const Tensor<T>& x, const AttentionMasks& masks) {
  Tensor<T> h = x;
  for (auto& layer : layers) h = layer->forward(h, masks);
  return h;
}

template <typename T>
TransformerDecoder<T>::TransformerDecoder(const TransformerConfig& c, int n, ag::Rng& rng) {
  for (int i = 0; i < n; ++i) {
    TransformerConfig ci = c;
    ci.dropout_seed = c.dropout_seed + 16 * uint64_t(i);
    layers.push_back(std::make_unique<TransformerDecoderLayer<T>>(ci, rng));
    this->register_module("layers." + std::to_string(i), layers.back().get());
  }
}

template <typename T>
Tensor<T> TransformerDecoder<T>::forward(const Tensor<T>& x, const Tensor<T>& memory, const AttentionMasks& self_masks,
                                         const AttentionMasks& memory_masks) {
  Tensor<T> h = x;
  for (auto& layer : layers) h = layer->forward(h, memory, self_masks, memory_masks);
  return h;
}

template <typename T>
Tensor<T> sinusoidal_encoding(int64_t length, int64_t d) {
  Tensor<T> pe = Tensor<T>::zeros({length, d});
  for (int64_t pos = 0; pos < length; ++pos)
    for (int64_t i = 0; i < d; i += 2) {
      const double angle = double(pos) / std::pow(10000.0, double(i) / double(d));
      pe.data()[pos * d + i] = T(std::sin(angle));
      if (i + 1 < d) pe.data()[pos * d + i + 1] = T(std::cos(angle));
    }
  return pe;
}

#define NN_INSTANTIATE(T)                    \
  template class TransformerEncoderLayer<T>; \
  template class TransformerDecoderLayer<T>; \
  template class TransformerEncoder<T>;      \
  template class TransformerDecoder<T>;      \
  template Tensor<T> sinusoidal_encoding<T>(int64_t, int64_t);
NN_INSTANTIATE(float)
NN_INSTANTIATE(double)

}  // namespace nn
