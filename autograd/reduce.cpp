// Reductions over one axis (viewed as [outer, n, inner]) or over all elements.
#include <cmath>

#include "autograd/ops.h"
#include "autograd/parallel.h"
#include "autograd/walk.h"

namespace ag {
namespace {

using detail::AxisView;

// The whole tensor as one axis: a reduction over all elements is a reduction over axis 0 of
// the flattened view, with a rank-0 result.
AxisView all_view(const Shape& s) { return {1, s.numel(), 1}; }

// y[o, i] = sum_k x[o, k, i] (scaled by `scale`); backward spreads g * scale back.
template <typename T>
Tensor<T> sum_impl(OpKind kind, const Tensor<T>& x, AxisView v, Shape out_shape, T scale) {
  Tensor<T> out = Tensor<T>::zeros(out_shape);
  const T* px = x.data();
  T* y = out.data();
  detail::parallel_for(v.outer * v.inner, v.outer * v.n * v.inner >= kParallelThreshold && v.outer * v.inner > 1,
                       [&](int64_t oi) {
                         const int64_t o = oi / v.inner, i = oi % v.inner;
                         T acc = 0;
                         for (int64_t k = 0; k < v.n; ++k) acc += px[(o * v.n + k) * v.inner + i];
                         y[oi] = acc * scale;
                       });
  record<T>(out, kind, {&x}, [v, scale](Node<T>& o) {
    Node<T>& nx = *o.inputs[0];
    T* gx = nx.grad_data();
    const T* g = o.grad.data();
    detail::parallel_for(v.outer * v.n, v.outer * v.n * v.inner >= kParallelThreshold, [&](int64_t ok) {
      const int64_t base = (ok / v.n) * v.inner;
      for (int64_t i = 0; i < v.inner; ++i) gx[ok * v.inner + i] += g[base + i] * scale;
    });
  });
  return out;
}

// y[o, i] = max_k x[o, k, i] (or min); the gradient goes to the first extreme element.
template <typename T>
Tensor<T> extreme_impl(OpKind kind, const Tensor<T>& x, AxisView v, Shape out_shape, bool is_max) {
  AG_CHECK(v.n > 0, op_name(kind), ": cannot reduce an empty axis of shape ", x.shape());
  Tensor<T> out = Tensor<T>::empty(out_shape);
  std::vector<int64_t> arg(v.outer * v.inner);  // the position of the extreme along the axis
  const T* px = x.data();
  T* y = out.data();
  for (int64_t oi = 0; oi < v.outer * v.inner; ++oi) {
    const int64_t o = oi / v.inner, i = oi % v.inner;
    int64_t best = 0;
    T best_value = px[o * v.n * v.inner + i];
    for (int64_t k = 1; k < v.n; ++k) {
      T value = px[(o * v.n + k) * v.inner + i];
      if (is_max ? value > best_value : value < best_value) best_value = value, best = k;
    }
    y[oi] = best_value;
    arg[oi] = best;
  }
  record<T>(out, kind, {&x}, [v, arg = std::move(arg)](Node<T>& o) {
    Node<T>& nx = *o.inputs[0];
    T* gx = nx.grad_data();
    const T* g = o.grad.data();
    for (int64_t oi = 0; oi < v.outer * v.inner; ++oi) {
      const int64_t outer = oi / v.inner, i = oi % v.inner;
      gx[(outer * v.n + arg[oi]) * v.inner + i] += g[oi];
    }
  });
  return out;
}

// Sum of squares of the vector at (outer, ., inner) = oi along the axis of view v.
template <typename T>
T squared_length(const T* px, const AxisView& v, int64_t oi) {
  const int64_t o = oi / v.inner, i = oi % v.inner;
  T acc = 0;
  for (int64_t k = 0; k < v.n; ++k) {
    const T value = px[(o * v.n + k) * v.inner + i];
    acc += value * value;
  }
  return acc;
}

}  // namespace

template <typename T>
Tensor<T> sum(const Tensor<T>& x) {
  return sum_impl(OpKind::sum, x, all_view(x.shape()), Shape{}, T(1));
}

template <typename T>
Tensor<T> sum(const Tensor<T>& x, int axis, bool keepdim) {
  int a = x.shape().normalize_axis(axis, "sum");
  return sum_impl(OpKind::sum, x, detail::axis_view(x.shape(), a), detail::reduced_shape(x.shape(), a, keepdim), T(1));
}

template <typename T>
Tensor<T> mean(const Tensor<T>& x) {
  AG_CHECK(x.numel() > 0, "mean: the tensor of shape ", x.shape(), " is empty");
  return sum_impl(OpKind::mean, x, all_view(x.shape()), Shape{}, T(1) / T(x.numel()));
}

template <typename T>
Tensor<T> mean(const Tensor<T>& x, int axis, bool keepdim) {
  int a = x.shape().normalize_axis(axis, "mean");
  AG_CHECK(x.shape()[a] > 0, "mean: axis ", axis, " of shape ", x.shape(), " is empty");
  return sum_impl(OpKind::mean, x, detail::axis_view(x.shape(), a), detail::reduced_shape(x.shape(), a, keepdim),
                  T(1) / T(x.shape()[a]));
}

template <typename T>
Tensor<T> max(const Tensor<T>& x) {
  return extreme_impl(OpKind::max, x, all_view(x.shape()), Shape{}, true);
}

template <typename T>
Tensor<T> max(const Tensor<T>& x, int axis, bool keepdim) {
  int a = x.shape().normalize_axis(axis, "max");
  return extreme_impl(OpKind::max, x, detail::axis_view(x.shape(), a), detail::reduced_shape(x.shape(), a, keepdim),
                      true);
}

template <typename T>
Tensor<T> min(const Tensor<T>& x) {
  return extreme_impl(OpKind::min, x, all_view(x.shape()), Shape{}, false);
}

template <typename T>
Tensor<T> min(const Tensor<T>& x, int axis, bool keepdim) {
  int a = x.shape().normalize_axis(axis, "min");
  return extreme_impl(OpKind::min, x, detail::axis_view(x.shape(), a), detail::reduced_shape(x.shape(), a, keepdim),
                      false);
}

template <typename T>
Tensor<T> norm(const Tensor<T>& x, int axis, bool keepdim) {
  int a = x.shape().normalize_axis(axis, "norm");
  AxisView v = detail::axis_view(x.shape(), a);
  Tensor<T> out = Tensor<T>::empty(detail::reduced_shape(x.shape(), a, keepdim));
  const T* px = x.data();
  T* y = out.data();
  detail::parallel_for(v.outer * v.inner, x.numel() >= kParallelThreshold, [&](int64_t oi) {
    y[oi] = std::sqrt(squared_length(px, v, oi));
  });
  // d|x|/dx = x / |x|.
  record<T>(out, OpKind::norm, {&x}, [v](Node<T>& o) {
    Node<T>& nx = *o.inputs[0];
    T* gx = nx.grad_data();
    const T *px = nx.value.data(), *y = o.value.data(), *g = o.grad.data();
    detail::parallel_for(v.outer * v.inner, v.outer * v.n * v.inner >= kParallelThreshold, [&](int64_t oi) {
      if (y[oi] == T(0)) return;
      const int64_t o = oi / v.inner, i = oi % v.inner;
      const T scale = g[oi] / y[oi];
      for (int64_t k = 0; k < v.n; ++k) {
        const int64_t at = (o * v.n + k) * v.inner + i;
        gx[at] += scale * px[at];
      }
    });
  });
  return out;
}

template <typename T>
Tensor<T> normalize(const Tensor<T>& x, int axis, ScalarOf<T> eps) {
  int a = x.shape().normalize_axis(axis, "normalize");
  AxisView v = detail::axis_view(x.shape(), a);
  Tensor<T> out = Tensor<T>::empty(x.shape());
  Storage<T> denom(v.outer * v.inner);  // max(|x|, eps) per vector
  const T* px = x.data();
  T* y = out.data();
  T* pd = denom.data();
  detail::parallel_for(v.outer * v.inner, x.numel() >= kParallelThreshold, [&](int64_t oi) {
    const int64_t o = oi / v.inner, i = oi % v.inner;
    pd[oi] = std::max(std::sqrt(squared_length(px, v, oi)), T(eps));
    for (int64_t k = 0; k < v.n; ++k) {
      const int64_t at = (o * v.n + k) * v.inner + i;
      y[at] = px[at] / pd[oi];
    }
  });
  // With n = |x| > eps: dy = (g - y (y.g)) / n. Where the norm is clamped at eps the
  // denominator is constant: dy = g / eps.
  record<T>(out, OpKind::normalize, {&x}, [v, eps](Node<T>& o) {
    Node<T>& nx = *o.inputs[0];
    T* gx = nx.grad_data();
    const T *y = o.value.data(), *g = o.grad.data(), *pd = o.saved[0].data();
    detail::parallel_for(v.outer * v.inner, v.outer * v.n * v.inner >= kParallelThreshold, [&](int64_t oi) {
      const int64_t o = oi / v.inner, i = oi % v.inner;
      T yg = 0;
      if (pd[oi] > T(eps))
        for (int64_t k = 0; k < v.n; ++k) {
          const int64_t at = (o * v.n + k) * v.inner + i;
          yg += y[at] * g[at];
        }
      for (int64_t k = 0; k < v.n; ++k) {
        const int64_t at = (o * v.n + k) * v.inner + i;
        gx[at] += (g[at] - y[at] * yg) / pd[oi];
      }
    });
  });
  if (out.requires_grad()) out.node().saved.push_back(std::move(denom));
  return out;
}

#define AG_INSTANTIATE(T)                               \
  template Tensor<T> sum(const Tensor<T>&);             \
  template Tensor<T> sum(const Tensor<T>&, int, bool);  \
  template Tensor<T> mean(const Tensor<T>&);            \
  template Tensor<T> mean(const Tensor<T>&, int, bool); \
  template Tensor<T> max(const Tensor<T>&);             \
  template Tensor<T> max(const Tensor<T>&, int, bool);  \
  template Tensor<T> min(const Tensor<T>&);             \
  template Tensor<T> min(const Tensor<T>&, int, bool);  \
  template Tensor<T> norm(const Tensor<T>&, int, bool); \
  template Tensor<T> normalize(const Tensor<T>&, int, ScalarOf<T>);
AG_INSTANTIATE(float)
AG_INSTANTIATE(double)

}  // namespace ag
