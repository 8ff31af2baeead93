#pragma once
// Transformer encoder and decoder layers (post-norm, as PyTorch's default norm_first=False,
// batch_first) and stacks of them; sinusoidal positional encoding.
//
// Legend: B batch, L sequence length, d model width. Parameter names follow PyTorch's
// (self_attn.*, multihead_attn.*, linear1.*, linear2.*, norm1.*, ...), stacks "layers.N.*".

#include <memory>

#include "nn/activation.h"
#include "nn/attention.h"

namespace nn {

struct TransformerConfig {
  int64_t d = 256;
  int64_t heads = 4;
  int64_t ff = 256;  // feed-forward width
  double dropout = 0.1;
  Activation activation = Activation::relu;
  uint64_t dropout_seed = 0;
};

// x = norm1(x + SelfAttn(x)); x = norm2(x + FF(x)), FF = linear2(dropout(act(linear1(x)))).
template <typename T>
class TransformerEncoderLayer : public Module<T> {
 public:
  TransformerEncoderLayer(const TransformerConfig& c, ag::Rng& rng);
  Tensor<T> forward(const Tensor<T>& x, const AttentionMasks& masks = {});  // [B, L, d] -> [B, L, d]
  MultiheadAttention<T> self_attn;
  Linear<T> linear1, linear2;
  LayerNorm<T> norm1, norm2;

 private:
  Dropout<T> dropout_, dropout1_, dropout2_;
  Activation activation_;
};

// x = norm1(x + SelfAttn(x)); x = norm2(x + CrossAttn(x, memory)); x = norm3(x + FF(x)).
template <typename T>
class TransformerDecoderLayer : public Module<T> {
 public:
  TransformerDecoderLayer(const TransformerConfig& c, ag::Rng& rng);
  // x [B, Lq, d], memory [B, Lk, d] -> [B, Lq, d].
  Tensor<T> forward(const Tensor<T>& x, const Tensor<T>& memory, const AttentionMasks& self_masks = {},
                    const AttentionMasks& memory_masks = {});
  MultiheadAttention<T> self_attn, multihead_attn;
  Linear<T> linear1, linear2;
  LayerNorm<T> norm1, norm2, norm3;

 private:
  Dropout<T> dropout_, dropout1_, dropout2_, dropout3_;
  Activation activation_;
};

template <typename T>
class TransformerEncoder : public Module<T> {
 public:
  TransformerEncoder(const TransformerConfig& c, int layers, ag::Rng& rng);
  Tensor<T> forward(const Tensor<T>& x, const AttentionMasks& masks = {});
  std::vector<std::unique_ptr<TransformerEncoderLayer<T>>> layers;
};

template <typename T>
class TransformerDecoder : public Module<T> {
 public:
  TransformerDecoder(const TransformerConfig& c, int layers, ag::Rng& rng);
  Tensor<T> forward(const Tensor<T>& x, const Tensor<T>& memory, const AttentionMasks& self_masks = {},
                    const AttentionMasks& memory_masks = {});
  std::vector<std::unique_ptr<TransformerDecoderLayer<T>>> layers;
};

// PE[pos, 2i] = sin(pos / 10000^(2i/d)), PE[pos, 2i+1] = cos(pos / 10000^(2i/d)): [L, d].
template <typename T>
Tensor<T> sinusoidal_encoding(int64_t length, int64_t d);

}  // namespace nn
