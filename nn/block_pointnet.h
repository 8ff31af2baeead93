#pragma once
// The PointNet of the authors' released code (model/pointnet.py; docs/DESIGN.md section 6): a stack
// of blocks, each three shared per-point layers and a max-pool, whose pooled (global) feature is
// concatenated back onto every point's first-layer (local) feature, mixed by a residual layer
// and normalised by a parameter-free LayerNorm. The last block returns the normalised global
// feature; a linear layer maps it to the output width.
//
//   block k (width w):  l = relu(A x)            local feature  [.., P, w]
//                       g = max_P(C relu(B l))   global feature [.., w]
//                       c = [g, l]                               [.., P, 2w]
//                       x = relu(norm(c + M c))                  (the last block: relu(norm(g)))
//   out = Linear(x_last)
//
// Legend: [..] any leading axes, P points per set, I input width. With a validity mask [.., P]
// (1 = valid) invalid points never win a max-pool, and a set with no valid point pools to zeros.
// Children "blocks.K.{0,1,2,mix}" and "out".

#include <memory>
#include <vector>

#include "nn/linear.h"

namespace nn {

template <typename T>
class BlockPointNet : public Module<T> {
 public:
  // widths: one per block (the released code's 32, 64, 128, 256, or 8, 8, 8, 16 for its
  // per-sensor net); out: the output width. options (ag::block_pointnet): recompute, the
  // backward computes the blocks' forward again instead of keeping their intermediates (worth it
  // where the points are many and the widths small, as in the DMI encoders' per-sensor nets);
  // unbiased_variance, the released code's norm.
  BlockPointNet(int64_t in, const std::vector<int64_t>& widths, int64_t out, ag::Rng& rng,
                ag::PointNetOptions options = {});
  Tensor<T> forward(const Tensor<T>& points, const ag::Mask* valid = nullptr) const;  // [.., P, I] -> [.., out]
  int64_t out_width() const { return out_.weight.dim(0); }

 private:
  struct Block {
    std::unique_ptr<Linear<T>> first, second, third, mix;  // mix: none in the last block
  };
  std::vector<Block> blocks_;
  Linear<T> out_;
  ag::PointNetOptions options_;
};

}  // namespace nn
