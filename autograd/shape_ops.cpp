// Ops that move elements around: reshape, permute, slice, concat, stack, index_select, concat_rows,
// gather, masked_fill and where. Each backward routes the gradient back along the same path.
#include <algorithm>
#include <numeric>

#include "autograd/ops.h"
#include "autograd/parallel.h"
#include "autograd/walk.h"

namespace ag {

template <typename T>
Tensor<T> reshape(const Tensor<T>& x, const std::vector<int64_t>& dims_in) {
  std::vector<int64_t> dims = dims_in;
  int inferred = -1;
  int64_t known = 1;
  for (int i = 0; i < int(dims.size()); ++i) {
    if (dims[i] == -1) {
      AG_CHECK(inferred < 0, "reshape: more than one -1 in the new shape for ", x.shape());
      inferred = i;
    } else {
      AG_CHECK(dims[i] >= 0, "reshape: negative dimension ", dims[i], " for ", x.shape());
      known *= dims[i];
    }
  }
  if (inferred >= 0) {
    AG_CHECK(known > 0 && x.numel() % known == 0, "reshape: cannot infer the -1 for ", x.numel(), " elements of shape ",
             x.shape());
    dims[inferred] = x.numel() / known;
  }
  Shape shape(dims);
  AG_CHECK(shape.numel() == x.numel(), "reshape: shape ", x.shape(), " (", x.numel(), " elements) cannot become ",
           shape, " (", shape.numel(), ")");
  Tensor<T> out = Tensor<T>::empty(shape);
  std::copy_n(x.data(), x.numel(), out.data());
  record<T>(out, OpKind::reshape, {&x}, [](Node<T>& o) {
    T* gx = o.inputs[0]->grad_data();
    const T* g = o.grad.data();
    const int64_t n = o.shape.numel();  // hoisted: the writes through gx could alias the shape
    for (int64_t i = 0; i < n; ++i) gx[i] += g[i];
  });
  return out;
}

template <typename T>
Tensor<T> permute(const Tensor<T>& x, const std::vector<int>& perm) {
  const int rank = x.rank();
  AG_CHECK(int(perm.size()) == rank, "permute: ", perm.size(), " axes given for shape ", x.shape());
  std::vector<int> seen(rank, 0);
  for (int p : perm) {
    AG_CHECK(p >= 0 && p < rank && !seen[p], "permute: the axes given are not a permutation of 0..", rank - 1,
             " for shape ", x.shape());
    seen[p] = 1;
  }
  std::vector<int64_t> dims(rank);
  detail::Strides in_strides = x.shape().strides(), read{};
  for (int i = 0; i < rank; ++i) dims[i] = x.shape()[perm[i]], read[i] = in_strides[perm[i]];
  Tensor<T> out = Tensor<T>::empty(Shape(dims));
  const T* px = x.data();
  T* y = out.data();
  std::array<detail::Strides, 1> s{read};
  detail::walk(out.shape(), s, [&](int64_t i, const std::array<int64_t, 1>& off) { y[i] = px[off[0]]; });
  record<T>(out, OpKind::permute, {&x}, [s](Node<T>& o) {
    T* gx = o.inputs[0]->grad_data();
    const T* g = o.grad.data();
    detail::walk(o.shape, s, [&](int64_t i, const std::array<int64_t, 1>& off) { gx[off[0]] += g[i]; });
  });
  return out;
}

template <typename T>
Tensor<T> slice(const Tensor<T>& x, int axis, int64_t start, int64_t end) {
  const int a = x.shape().normalize_axis(axis, "slice");
  const int64_t n = x.shape()[a];
  AG_CHECK(0 <= start && start <= end && end <= n, "slice: range [", start, ", ", end, ") is not inside axis ", axis,
           " of shape ", x.shape());
  const detail::AxisView v = detail::axis_view(x.shape(), a);
  Shape shape = x.shape();
  shape[a] = end - start;
  Tensor<T> out = Tensor<T>::empty(shape);
  const int64_t len = (end - start) * v.inner;
  for (int64_t o = 0; o < v.outer; ++o) std::copy_n(x.data() + (o * n + start) * v.inner, len, out.data() + o * len);
  record<T>(out, OpKind::slice, {&x}, [v, n, start, len](Node<T>& o) {
    T* gx = o.inputs[0]->grad_data();
    const T* g = o.grad.data();
    for (int64_t outer = 0; outer < v.outer; ++outer)
      for (int64_t i = 0; i < len; ++i) gx[(outer * n + start) * v.inner + i] += g[outer * len + i];
  });
  return out;
}

namespace {

// Joins `xs` along axis `a` of `shape` (their sizes there summing to shape[a]); used by concat
// (existing axis) and stack (new axis of size 1 per input).
template <typename T>
Tensor<T> join(OpKind kind, const std::vector<Tensor<T>>& xs, const Shape& shape, int a) {
  const detail::AxisView v = detail::axis_view(shape, a);
  std::vector<int64_t> offsets, sizes;  // per input: first index on the axis, and its size there
  int64_t at = 0;
  for (const Tensor<T>& x : xs) {
    const int64_t size = x.numel() / std::max<int64_t>(v.outer * v.inner, 1);
    offsets.push_back(at);
    sizes.push_back(size);
    at += size;
  }
  Tensor<T> out = Tensor<T>::empty(shape);
  for (size_t k = 0; k < xs.size(); ++k) {
    const int64_t len = sizes[k] * v.inner;
    for (int64_t o = 0; o < v.outer; ++o)
      std::copy_n(xs[k].data() + o * len, len, out.data() + (o * v.n + offsets[k]) * v.inner);
  }
  record<T>(out, kind, xs, [v, offsets, sizes](Node<T>& o) {
    for (size_t k = 0; k < o.inputs.size(); ++k) {
      Node<T>& nx = *o.inputs[k];
      if (!nx.requires_grad) continue;
      T* gx = nx.grad_data();
      const T* g = o.grad.data();
      const int64_t len = sizes[k] * v.inner;
      for (int64_t outer = 0; outer < v.outer; ++outer)
        for (int64_t i = 0; i < len; ++i) gx[outer * len + i] += g[(outer * v.n + offsets[k]) * v.inner + i];
    }
  });
  return out;
}

}  // namespace

template <typename T>
Tensor<T> concat(const std::vector<Tensor<T>>& xs, int axis) {
  AG_CHECK(!xs.empty(), "concat: no tensors given");
  const int a = xs[0].shape().normalize_axis(axis, "concat");
  Shape shape = xs[0].shape();
  shape[a] = 0;
  for (const Tensor<T>& x : xs) {
    bool ok = x.rank() == shape.rank();
    for (int i = 0; ok && i < shape.rank(); ++i) ok = i == a || x.shape()[i] == shape[i];
    AG_CHECK(ok, "concat: shape ", x.shape(), " does not match ", xs[0].shape(), " outside axis ", axis);
    shape[a] += x.shape()[a];
  }
  return join(OpKind::concat, xs, shape, a);
}

template <typename T>
Tensor<T> stack(const std::vector<Tensor<T>>& xs, int axis) {
  AG_CHECK(!xs.empty(), "stack: no tensors given");
  for (const Tensor<T>& x : xs)
    AG_CHECK(x.shape() == xs[0].shape(), "stack: shapes ", xs[0].shape(), " and ", x.shape(), " differ");
  std::vector<int64_t> dims = xs[0].shape().dims();
  const int rank = int(dims.size()) + 1;
  const int a = axis < 0 ? axis + rank : axis;
  AG_CHECK(a >= 0 && a < rank, "stack: axis ", axis, " is out of range for ", rank, " axes");
  dims.insert(dims.begin() + a, int64_t(xs.size()));
  return join(OpKind::stack, xs, Shape(dims), a);
}

template <typename T>
Tensor<T> index_select(const Tensor<T>& x, int axis, const Index& index) {
  const int a = x.shape().normalize_axis(axis, "index_select");
  AG_CHECK(index.shape.rank() == 1, "index_select: the index must be 1-D, got shape ", index.shape);
  const int64_t n = x.shape()[a], m = index.shape[0];
  for (int64_t k = 0; k < m; ++k)
    AG_CHECK(index.values[k] >= 0 && index.values[k] < n, "index_select: index ", index.values[k], " at position ", k,
             " is out of range for axis ", axis, " of shape ", x.shape());
  const detail::AxisView v = detail::axis_view(x.shape(), a);
  Shape shape = x.shape();
  shape[a] = m;
  Tensor<T> out = Tensor<T>::empty(shape);
  for (int64_t o = 0; o < v.outer; ++o)
    for (int64_t k = 0; k < m; ++k)
      std::copy_n(x.data() + (o * n + index.values[k]) * v.inner, v.inner, out.data() + (o * m + k) * v.inner);
  record<T>(out, OpKind::index_select, {&x}, [v, n, m, idx = index.values](Node<T>& o) {
    T* gx = o.inputs[0]->grad_data();
    const T* g = o.grad.data();
    for (int64_t outer = 0; outer < v.outer; ++outer)
      for (int64_t k = 0; k < m; ++k)
        for (int64_t i = 0; i < v.inner; ++i)
          gx[(outer * n + idx[k]) * v.inner + i] += g[(outer * m + k) * v.inner + i];
  });
  return out;
}

template <typename T>
Tensor<T> gather(const Tensor<T>& x, int axis, const Index& index) {
  const int a = x.shape().normalize_axis(axis, "gather");
  AG_CHECK(index.shape.rank() == x.rank(), "gather: index of shape ", index.shape, " needs the rank of ", x.shape());
  for (int i = 0; i < x.rank(); ++i)
    AG_CHECK(i == a || index.shape[i] <= x.shape()[i], "gather: index shape ", index.shape, " exceeds ", x.shape(),
             " on axis ", i);
  // Element i of the output reads x at offset(i without the axis) + index[i] * stride(axis).
  detail::Strides xs = x.shape().strides(), read = xs;
  read[a] = 0;
  const int64_t n = x.shape()[a], axis_stride = xs[a];
  std::vector<int64_t> offsets(index.shape.numel());
  std::array<detail::Strides, 1> s{read};
  detail::walk(index.shape, s, [&](int64_t i, const std::array<int64_t, 1>& off) {
    const int64_t k = index.values[i];
    AG_CHECK(k >= 0 && k < n, "gather: index ", k, " at flat position ", i, " is out of range for axis ", axis,
             " of shape ", x.shape());
    offsets[i] = off[0] + k * axis_stride;
  });
  Tensor<T> out = Tensor<T>::empty(index.shape);
  T* po = out.data();
  const T* px = x.data();
  for (size_t i = 0; i < offsets.size(); ++i) po[i] = px[offsets[i]];
  record<T>(out, OpKind::gather, {&x}, [offsets = std::move(offsets)](Node<T>& o) {
    T* gx = o.inputs[0]->grad_data();
    const T* g = o.grad.data();
    for (size_t i = 0; i < offsets.size(); ++i) gx[offsets[i]] += g[i];
  });
  return out;
}

template <typename T>
Tensor<T> masked_fill(const Tensor<T>& x, const Mask& mask, ScalarOf<T> value) {
  Shape shape = broadcast_shapes(mask.shape, x.shape(), "masked_fill");
  AG_CHECK(shape == x.shape(), "masked_fill: mask of shape ", mask.shape, " does not broadcast to ", x.shape());
  std::vector<uint8_t> keep(x.numel());  // 1 where x passes through
  std::array<detail::Strides, 1> s{broadcast_strides(mask.shape, shape)};
  detail::walk(shape, s, [&](int64_t i, const std::array<int64_t, 1>& off) { keep[i] = !mask.values[off[0]]; });
  Tensor<T> out = Tensor<T>::empty(shape);
  T* po = out.data();
  const T* px = x.data();
  for (size_t i = 0; i < keep.size(); ++i) po[i] = keep[i] ? px[i] : T(value);
  record<T>(out, OpKind::masked_fill, {&x}, [keep = std::move(keep)](Node<T>& o) {
    T* gx = o.inputs[0]->grad_data();
    const T* g = o.grad.data();
    for (size_t i = 0; i < keep.size(); ++i)
      if (keep[i]) gx[i] += g[i];
  });
  return out;
}

template <typename T>
Tensor<T> where(const Mask& mask, const Tensor<T>& a, const Tensor<T>& b) {
  Shape shape = broadcast_shapes(broadcast_shapes(a.shape(), b.shape(), "where"), mask.shape, "where");
  std::array<detail::Strides, 3> s{broadcast_strides(mask.shape, shape), broadcast_strides(a.shape(), shape),
                                   broadcast_strides(b.shape(), shape)};
  Tensor<T> out = Tensor<T>::empty(shape);
  const T *pa = a.data(), *pb = b.data();
  T* y = out.data();
  detail::walk(shape, s, [&](int64_t i, const std::array<int64_t, 3>& off) {
    y[i] = mask.values[off[0]] ? pa[off[1]] : pb[off[2]];
  });
  record<T>(out, OpKind::where, {&a, &b}, [s, m = mask.values](Node<T>& o) {
    Node<T>& na = *o.inputs[0];
    Node<T>& nb = *o.inputs[1];
    T* ga = na.requires_grad ? na.grad_data() : nullptr;
    T* gb = nb.requires_grad ? nb.grad_data() : nullptr;
    const T* g = o.grad.data();
    detail::walk(o.shape, s, [&](int64_t i, const std::array<int64_t, 3>& off) {
      if (m[off[0]]) {
        if (ga) ga[off[1]] += g[i];
      } else if (gb) {
        gb[off[2]] += g[i];
      }
    });
  });
  return out;
}

template <typename T>
Tensor<T> concat_rows(const std::vector<RowPart<T>>& parts, const Shape& leading) {
  AG_CHECK(!parts.empty(), "concat_rows: no parts given");
  const int64_t R = leading.numel();
  std::vector<int64_t> widths, offsets;
  int64_t width = 0;
  for (size_t k = 0; k < parts.size(); ++k) {
    const Tensor<T>& t = parts[k].tensor;
    if (parts[k].rows) {
      const Index& rows = *parts[k].rows;
      AG_CHECK(t.rank() == 2 && rows.shape.numel() == R, "concat_rows: part ", k, " is a table of shape ", t.shape(),
               " looked up by ", rows.shape.numel(), " rows, expected [V, w] and ", R);
      for (int64_t r = 0; r < R; ++r)
        AG_CHECK(rows.values[r] >= 0 && rows.values[r] < t.dim(0), "concat_rows: part ", k, ": row ", rows.values[r],
                 " at position ", r, " is out of range for a table of ", t.dim(0), " rows");
    } else {
      bool ok = t.rank() == leading.rank() + 1;
      for (int i = 0; ok && i < leading.rank(); ++i) ok = t.shape()[i] == leading[i];
      AG_CHECK(ok, "concat_rows: part ", k, " of shape ", t.shape(), " does not have the leading shape ", leading);
    }
    widths.push_back(t.shape()[t.rank() - 1]);
    offsets.push_back(width);
    width += widths.back();
  }
  std::vector<int64_t> dims = leading.dims();
  dims.push_back(width);
  Tensor<T> out = Tensor<T>::empty(Shape(dims));
  T* y = out.data();
  const int64_t rows_per_chunk = std::max<int64_t>(1, kParallelThreshold / std::max<int64_t>(width, 1));
  const int64_t chunks = (R + rows_per_chunk - 1) / rows_per_chunk;
  detail::parallel_for(chunks, chunks > 1, [&](int64_t c) {
    for (size_t k = 0; k < parts.size(); ++k) {
      const T* x = parts[k].tensor.data();
      const int64_t w = widths[k];
      const int64_t* picked = parts[k].rows ? parts[k].rows->values.data() : nullptr;
      for (int64_t r = c * rows_per_chunk; r < std::min(R, (c + 1) * rows_per_chunk); ++r)
        std::copy_n(x + (picked ? picked[r] : r) * w, w, y + r * width + offsets[k]);
    }
  });
  std::vector<Tensor<T>> inputs;
  std::vector<std::vector<int64_t>> picks;
  for (const RowPart<T>& p : parts) {
    inputs.push_back(p.tensor);
    picks.push_back(p.rows ? p.rows->values : std::vector<int64_t>{});
  }
  record<T>(out, OpKind::concat_rows, inputs, [R, width, widths, offsets, rows_per_chunk, chunks, picks](Node<T>& o) {
    const T* g = o.grad.data();
    // The composed ops' backward reaches the parts from the last to the first (reverse
    // topological order), and a table's rows in lookup order: so here.
    for (size_t k = o.inputs.size(); k-- > 0;) {
      Node<T>& nx = *o.inputs[k];
      if (!nx.requires_grad) continue;
      T* gx = nx.grad_data();
      const int64_t w = widths[k], at = offsets[k];
      if (!picks[k].empty()) {
        const int64_t* picked = picks[k].data();
        for (int64_t r = 0; r < R; ++r)
          for (int64_t i = 0; i < w; ++i) gx[picked[r] * w + i] += g[r * width + at + i];
      } else {
        detail::parallel_for(chunks, chunks > 1, [&](int64_t c) {
          for (int64_t r = c * rows_per_chunk; r < std::min(R, (c + 1) * rows_per_chunk); ++r)
            for (int64_t i = 0; i < w; ++i) gx[r * w + i] += g[r * width + at + i];
        });
      }
    }
  });
  return out;
}

#define AG_INSTANTIATE(T)                                                     \
  template Tensor<T> reshape(const Tensor<T>&, const std::vector<int64_t>&);  \
  template Tensor<T> permute(const Tensor<T>&, const std::vector<int>&);      \
  template Tensor<T> slice(const Tensor<T>&, int, int64_t, int64_t);          \
  template Tensor<T> concat(const std::vector<Tensor<T>>&, int);              \
  template Tensor<T> stack(const std::vector<Tensor<T>>&, int);               \
  template Tensor<T> index_select(const Tensor<T>&, int, const Index&);       \
  template Tensor<T> concat_rows(const std::vector<RowPart<T>>&, const Shape&); \
  template Tensor<T> gather(const Tensor<T>&, int, const Index&);             \
  template Tensor<T> masked_fill(const Tensor<T>&, const Mask&, ScalarOf<T>); \
  template Tensor<T> where(const Mask&, const Tensor<T>&, const Tensor<T>&);
AG_INSTANTIATE(float)
AG_INSTANTIATE(double)

}  // namespace ag
