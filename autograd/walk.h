#pragma once
// Internal to autograd/: iteration over a (broadcast) shape, the one place broadcasting lives.

#include <array>

#include "autograd/shape.h"

namespace ag::detail {

using Strides = std::array<int64_t, kMaxRank>;

// Calls f(i, off) for every element i of `shape` in row-major order, where off[k] is the offset
// of that element in operand k read with strides[k] (0 on broadcast axes). Serial and in order,
// so accumulating through it is deterministic.
template <size_t N, typename F>
void walk(const Shape& shape, const std::array<Strides, N>& strides, F&& f) {
  const int rank = shape.rank();
  const int64_t total = shape.numel();
  if (total == 0) return;
  std::array<int64_t, N> off{};
  if (rank == 0) {
    f(int64_t(0), off);
    return;
  }
  const int last = rank - 1;
  const int64_t inner = shape[last];
  std::array<int64_t, kMaxRank> counter{};
  for (int64_t i = 0; i < total; i += inner) {
    std::array<int64_t, N> o = off;
    for (int64_t j = 0; j < inner; ++j) {
      f(i + j, o);
      for (size_t k = 0; k < N; ++k) o[k] += strides[k][last];
    }
    // Advance the counter over the outer axes, carrying like an odometer.
    for (int axis = last - 1; axis >= 0; --axis) {
      for (size_t k = 0; k < N; ++k) off[k] += strides[k][axis];
      if (++counter[axis] < shape[axis]) break;
      for (size_t k = 0; k < N; ++k) off[k] -= strides[k][axis] * shape[axis];
      counter[axis] = 0;
    }
  }
}

// A view of axis `axis` of `shape` as [outer, n, inner]: reductions and axis ops loop over it.
struct AxisView {
  int64_t outer = 1, n = 1, inner = 1;
};
inline AxisView axis_view(const Shape& shape, int axis) {
  AxisView v;
  for (int i = 0; i < axis; ++i) v.outer *= shape[i];
  v.n = shape[axis];
  for (int i = axis + 1; i < shape.rank(); ++i) v.inner *= shape[i];
  return v;
}

// `shape` with axis `axis` removed (keepdim false) or set to 1 (keepdim true).
inline Shape reduced_shape(const Shape& shape, int axis, bool keepdim) {
  std::vector<int64_t> dims = shape.dims();
  if (keepdim)
    dims[axis] = 1;
  else
    dims.erase(dims.begin() + axis);
  return Shape(dims);
}

}  // namespace ag::detail
