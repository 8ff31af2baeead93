#pragma once
// Multi-head attention (PyTorch's nn.MultiheadAttention, batch_first) and its masks.
//
// Legend: B batch, Lq query length, Lk key length, d model width, H heads, dh = d / H.

#include "nn/linear.h"

namespace nn {

// Which query-key pairs are blocked. Every mask uses PyTorch's boolean convention: 1 = this
// pair may NOT attend. A query row with every key blocked is an error (softmax of nothing).
struct AttentionMasks {
  const ag::Mask* attn_mask = nullptr;         // [Lq, Lk], any pattern (e.g. alignment_mask)
  const ag::Mask* key_padding_mask = nullptr;  // [B, Lk]: padded keys
  bool causal = false;                         // query i may not see keys j > i
};

// MeshRet's alignment mask for the decoder's cross-attention over `length` tokens whose first
// `prefix` are shared (the geometry token): query i may attend to keys j < prefix and j == i.
ag::Mask alignment_mask(int64_t length, int64_t prefix = 1);
// The released code's mask for the same attention (model/retnet.py): query 0 (the geometry
// token) may attend to every key, query i > 0 to key i alone.
ag::Mask released_alignment_mask(int64_t length);

// Parameters named as PyTorch's: in_proj_weight [3d, d] (xavier-uniform), in_proj_bias [3d]
// (zeros), out_proj.weight [d, d], out_proj.bias [d] (zeros).
template <typename T>
class MultiheadAttention : public Module<T> {
 public:
  MultiheadAttention(int64_t d, int64_t heads, ag::Rng& rng, double dropout = 0.0, uint64_t dropout_seed = 0);
  // query [B, Lq, d], key and value [B, Lk, d] -> [B, Lq, d].
  Tensor<T> forward(const Tensor<T>& query, const Tensor<T>& key, const Tensor<T>& value,
                    const AttentionMasks& masks = {});
  int64_t d, heads;
  Tensor<T> in_proj_weight, in_proj_bias;
  Linear<T> out_proj;

 private:
  Dropout<T> dropout_;
};

}  // namespace nn
