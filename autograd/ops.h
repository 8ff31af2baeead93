#pragma once
// The differentiable ops of autograd/. Each is one function that computes its result and records
// one backward closure (see the .cpp files, one per group). All ops check their arguments and
// fail with ag::Error naming the op and the shapes.
//
// Legend: "[..]" any leading axes; an axis argument may be negative (counting from the end).
// Broadcasting follows numpy: trailing axes are aligned, an axis of size 1 stretches.

#include <functional>
#include <type_traits>
#include <vector>

#include "autograd/tensor.h"

namespace ag {

// A scalar argument that takes part in no template deduction, so x * 2.0 works for float x.
template <typename T>
using ScalarOf = std::type_identity_t<T>;

// Integer index tensor and boolean mask, for gather-like ops and masks (not differentiable).
struct Index {
  Shape shape;
  std::vector<int64_t> values;
  Index() = default;
  Index(std::vector<int64_t> v) : shape({int64_t(v.size())}), values(std::move(v)) {}
  Index(Shape s, std::vector<int64_t> v);
};
struct Mask {
  Shape shape;
  std::vector<uint8_t> values;  // 0 or 1
  Mask() = default;
  Mask(Shape s, std::vector<uint8_t> v);
};

// ---- element-wise (elementwise.cpp) ----
template <typename T>
Tensor<T> add(const Tensor<T>& a, const Tensor<T>& b);  // broadcasting
template <typename T>
Tensor<T> sub(const Tensor<T>& a, const Tensor<T>& b);
template <typename T>
Tensor<T> mul(const Tensor<T>& a, const Tensor<T>& b);
template <typename T>
Tensor<T> div(const Tensor<T>& a, const Tensor<T>& b);
template <typename T>
Tensor<T> neg(const Tensor<T>& x);
template <typename T>
Tensor<T> add_scalar(const Tensor<T>& x, ScalarOf<T> s);  // x + s
template <typename T>
Tensor<T> mul_scalar(const Tensor<T>& x, ScalarOf<T> s);  // x * s
template <typename T>
Tensor<T> exp(const Tensor<T>& x);
template <typename T>
Tensor<T> log(const Tensor<T>& x);
template <typename T>
Tensor<T> sqrt(const Tensor<T>& x);
template <typename T>
Tensor<T> pow(const Tensor<T>& x, ScalarOf<T> exponent);
template <typename T>
Tensor<T> abs(const Tensor<T>& x);  // gradient sign(x), 0 at 0
template <typename T>
Tensor<T> clamp(const Tensor<T>& x, ScalarOf<T> lo, ScalarOf<T> hi);  // gradient 0 outside [lo, hi]
template <typename T>
Tensor<T> relu(const Tensor<T>& x);
template <typename T>
Tensor<T> leaky_relu(const Tensor<T>& x, ScalarOf<T> negative_slope = T(0.01));
template <typename T>
Tensor<T> gelu(const Tensor<T>& x);  // exact (erf) form, PyTorch's default
template <typename T>
Tensor<T> tanh(const Tensor<T>& x);
template <typename T>
Tensor<T> sigmoid(const Tensor<T>& x);

template <typename T>
Tensor<T> operator+(const Tensor<T>& a, const Tensor<T>& b) {
  return add(a, b);
}
template <typename T>
Tensor<T> operator-(const Tensor<T>& a, const Tensor<T>& b) {
  return sub(a, b);
}
template <typename T>
Tensor<T> operator*(const Tensor<T>& a, const Tensor<T>& b) {
  return mul(a, b);
}
template <typename T>
Tensor<T> operator/(const Tensor<T>& a, const Tensor<T>& b) {
  return div(a, b);
}
template <typename T>
Tensor<T> operator-(const Tensor<T>& x) {
  return neg(x);
}
template <typename T>
Tensor<T> operator+(const Tensor<T>& x, ScalarOf<T> s) {
  return add_scalar(x, s);
}
template <typename T>
Tensor<T> operator+(ScalarOf<T> s, const Tensor<T>& x) {
  return add_scalar(x, s);
}
template <typename T>
Tensor<T> operator-(const Tensor<T>& x, ScalarOf<T> s) {
  return add_scalar(x, -s);
}
template <typename T>
Tensor<T> operator-(ScalarOf<T> s, const Tensor<T>& x) {
  return add_scalar(neg(x), s);
}
template <typename T>
Tensor<T> operator*(const Tensor<T>& x, ScalarOf<T> s) {
  return mul_scalar(x, s);
}
template <typename T>
Tensor<T> operator*(ScalarOf<T> s, const Tensor<T>& x) {
  return mul_scalar(x, s);
}
template <typename T>
Tensor<T> operator/(const Tensor<T>& x, ScalarOf<T> s) {
  return mul_scalar(x, T(1) / s);
}

// ---- reductions (reduce.cpp): over one axis, or over all elements to a rank-0 tensor ----
template <typename T>
Tensor<T> sum(const Tensor<T>& x);
template <typename T>
Tensor<T> sum(const Tensor<T>& x, int axis, bool keepdim = false);
template <typename T>
Tensor<T> mean(const Tensor<T>& x);
template <typename T>
Tensor<T> mean(const Tensor<T>& x, int axis, bool keepdim = false);
// max and min send the gradient to the first arg-max (arg-min).
template <typename T>
Tensor<T> max(const Tensor<T>& x);
template <typename T>
Tensor<T> max(const Tensor<T>& x, int axis, bool keepdim = false);
template <typename T>
Tensor<T> min(const Tensor<T>& x);
template <typename T>
Tensor<T> min(const Tensor<T>& x, int axis, bool keepdim = false);
// Euclidean norm along an axis; its gradient is taken as 0 where the norm is 0.
template <typename T>
Tensor<T> norm(const Tensor<T>& x, int axis, bool keepdim = false);
// x / max(|x|, eps) along an axis (keeps the shape), as torch.nn.functional.normalize.
template <typename T>
Tensor<T> normalize(const Tensor<T>& x, int axis, ScalarOf<T> eps = T(1e-12));

// ---- linear algebra (linalg.cpp) ----
// [.., M, K] x [.., K, N] -> [.., M, N]; the leading (batch) axes broadcast. Eigen's GEMM.
template <typename T>
Tensor<T> matmul(const Tensor<T>& a, const Tensor<T>& b);
// Swaps the last two axes: [.., M, N] -> [.., N, M].
template <typename T>
Tensor<T> transpose(const Tensor<T>& x);
// Cross product of 3-vectors along `axis` (size 3); a and b have the same shape.
template <typename T>
Tensor<T> cross(const Tensor<T>& a, const Tensor<T>& b, int axis = -1);

// ---- shape (shape_ops.cpp) ----
// One dimension may be -1 (inferred).
template <typename T>
Tensor<T> reshape(const Tensor<T>& x, const std::vector<int64_t>& dims);
// Output axis i is input axis perm[i].
template <typename T>
Tensor<T> permute(const Tensor<T>& x, const std::vector<int>& perm);
// Elements [start, end) of `axis`.
template <typename T>
Tensor<T> slice(const Tensor<T>& x, int axis, int64_t start, int64_t end);
// Joins tensors along an existing axis (concat) or a new one (stack).
template <typename T>
Tensor<T> concat(const std::vector<Tensor<T>>& xs, int axis);
template <typename T>
Tensor<T> stack(const std::vector<Tensor<T>>& xs, int axis);
// Picks entries of `axis` by a 1-D index: out has index.size() there (torch.index_select).
template <typename T>
Tensor<T> index_select(const Tensor<T>& x, int axis, const Index& index);
// One part of concat_rows: a tensor [leading..., w] whose rows are the output's (rows null), or a
// table [V, w] whose rows the index picks, one for each output row (an embedding lookup).
template <typename T>
struct RowPart {
  Tensor<T> tensor;
  const Index* rows = nullptr;
};
// out[r] = the parts' rows r side by side, of shape leading + [the widths' sum]: the same as
// concat(.., -1) of the dense parts and index_select(table, 0, rows) reshaped, without writing
// the lookups out first, in parallel, and with the same gradients to the last bit.
template <typename T>
Tensor<T> concat_rows(const std::vector<RowPart<T>>& parts, const Shape& leading);
// out[.., i, ..] = x[.., index[.., i, ..], ..] along `axis`; index has x's rank and its shape is
// the output's; on the other axes it must not exceed x (torch.gather).
template <typename T>
Tensor<T> gather(const Tensor<T>& x, int axis, const Index& index);
// value where mask (broadcast to x) is set, x elsewhere.
template <typename T>
Tensor<T> masked_fill(const Tensor<T>& x, const Mask& mask, ScalarOf<T> value);
// a where mask is set, b elsewhere; mask, a and b broadcast together.
template <typename T>
Tensor<T> where(const Mask& mask, const Tensor<T>& a, const Tensor<T>& b);

// ---- fused (fused.cpp) ----
template <typename T>
Tensor<T> softmax(const Tensor<T>& x);  // over the last axis
template <typename T>
Tensor<T> log_softmax(const Tensor<T>& x);  // over the last axis
// (x - mean) / sqrt(var + eps) * gamma + beta over the last axis D; gamma, beta: [D].
template <typename T>
Tensor<T> layer_norm(const Tensor<T>& x, const Tensor<T>& gamma, const Tensor<T>& beta, ScalarOf<T> eps = T(1e-5));
// x W^T + b: x [.., I], W [O, I], b [O] or undefined -> [.., O].
template <typename T>
Tensor<T> linear(const Tensor<T>& x, const Tensor<T>& W, const Tensor<T>& b = {});
// a.b / (max(|a|, eps) max(|b|, eps)) along `axis` (finite gradient at zero length); same shapes.
template <typename T>
Tensor<T> cosine_similarity(const Tensor<T>& a, const Tensor<T>& b, int axis = -1, ScalarOf<T> eps = T(1e-8));

// ---- the block PointNet (pointnet_op.cpp) ----
// One block of nn/block_pointnet.h: first, second and third [w, in], [w, w], [w, w] with biases
// [w], and mix [2w, 2w], [2w] (undefined in the last block).
template <typename T>
struct PointNetBlock {
  Tensor<T> first_weight, first_bias, second_weight, second_bias, third_weight, third_bias, mix_weight, mix_bias;
};
struct PointNetOptions {
  // Keep only the inputs and compute the forward again in the backward; else keep the
  // intermediates (about 8 floats per point and unit of width).
  bool recompute = false;
  // The norms' variance divides by D - 1, not D: the released code's PointNet norm (torch's
  // var() is unbiased), where nn.LayerNorm's and layer_norm's divide by D.
  bool unbiased_variance = false;
};
// The blocks of nn/block_pointnet.h over sets of points, as one op: points [.., P, I] (a valid
// mask [.., P] or null) -> the last block's relu(norm(global)) [.., w_last]. The same function
// as composing linear, relu, max, concat and layer_norm (eps 1e-5, no scale or shift), within
// rounding.
template <typename T>
Tensor<T> block_pointnet(const Tensor<T>& points, const Mask* valid, const std::vector<PointNetBlock<T>>& blocks,
                         const PointNetOptions& options = {});

// ---- recomputation (checkpoint.cpp) ----
// y = f(inputs), computed without keeping f's intermediate tensors; the backward runs f again,
// recording, on copies of the inputs and backpropagates through that (gradient checkpointing,
// as torch.utils.checkpoint). Trades a second forward of f for the memory of its graph. f must
// compute the same thing both times (no dropout or other randomness) and may use tensors it
// captures: those that need gradients (parameters) go in `captured`, so that the op is recorded
// even when no input needs a gradient; the backward's inner pass accumulates into them directly.
// What f refers to (modules, masks) must outlive the backward.
template <typename T>
Tensor<T> checkpoint(const std::function<Tensor<T>(const std::vector<Tensor<T>>&)>& f,
                     const std::vector<Tensor<T>>& inputs, const std::vector<Tensor<T>>& captured = {});

}  // namespace ag
