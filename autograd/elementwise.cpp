// Element-wise ops: binary ones broadcast (numpy rules), unary ones map.
#include <cmath>

#include "autograd/ops.h"
#include "autograd/parallel.h"
#include "autograd/walk.h"

namespace ag {
namespace {

using detail::Strides;
using detail::walk;

// out = f(a, b) with broadcasting. Each partial da(a, b, y), db(a, b, y) is dy/da, dy/db at one
// element; the backward multiplies it by the upstream gradient and sums it back to the input's
// shape (the walk visits elements in order, so the sum is deterministic).
template <typename T, typename F, typename DA, typename DB>
Tensor<T> binary_op(OpKind kind, const Tensor<T>& a, const Tensor<T>& b, F f, DA da, DB db) {
  const char* name = op_name(kind).data();
  Shape shape = broadcast_shapes(a.shape(), b.shape(), name);
  Tensor<T> out = Tensor<T>::empty(shape);
  const T *pa = a.data(), *pb = b.data();
  T* y = out.data();
  const bool same = a.shape() == shape && b.shape() == shape;
  if (same) {
    const int64_t n = shape.numel();
    detail::parallel_for(n, n >= kParallelThreshold, [&](int64_t i) { y[i] = f(pa[i], pb[i]); });
  } else {
    std::array<Strides, 2> s{broadcast_strides(a.shape(), shape), broadcast_strides(b.shape(), shape)};
    walk(shape, s, [&](int64_t i, const std::array<int64_t, 2>& o) { y[i] = f(pa[o[0]], pb[o[1]]); });
  }
  record<T>(out, kind, {&a, &b}, [da, db, same](Node<T>& o) {
    Node<T>& na = *o.inputs[0];
    Node<T>& nb = *o.inputs[1];
    const T *pa = na.value.data(), *pb = nb.value.data(), *y = o.value.data(), *g = o.grad.data();
    const int64_t n = o.shape.numel();
    if (same) {
      if (na.requires_grad) {
        T* ga = na.grad_data();
        detail::parallel_for(n, n >= kParallelThreshold, [&](int64_t i) { ga[i] += g[i] * da(pa[i], pb[i], y[i]); });
      }
      if (nb.requires_grad) {
        T* gb = nb.grad_data();
        detail::parallel_for(n, n >= kParallelThreshold, [&](int64_t i) { gb[i] += g[i] * db(pa[i], pb[i], y[i]); });
      }
      return;
    }
    std::array<Strides, 2> s{broadcast_strides(na.shape, o.shape), broadcast_strides(nb.shape, o.shape)};
    if (na.requires_grad) {
      T* ga = na.grad_data();
      walk(o.shape, s, [&](int64_t i, const std::array<int64_t, 2>& off) {
        ga[off[0]] += g[i] * da(pa[off[0]], pb[off[1]], y[i]);
      });
    }
    if (nb.requires_grad) {
      T* gb = nb.grad_data();
      walk(o.shape, s, [&](int64_t i, const std::array<int64_t, 2>& off) {
        gb[off[1]] += g[i] * db(pa[off[0]], pb[off[1]], y[i]);
      });
    }
  });
  return out;
}

// out = f(x); dfdx(x, y) is the derivative at one element.
template <typename T, typename F, typename D>
Tensor<T> unary_op(OpKind kind, const Tensor<T>& x, F f, D dfdx) {
  Tensor<T> out = Tensor<T>::empty(x.shape());
  const T* px = x.data();
  T* y = out.data();
  const int64_t n = x.numel();
  detail::parallel_for(n, n >= kParallelThreshold, [&](int64_t i) { y[i] = f(px[i]); });
  record<T>(out, kind, {&x}, [dfdx](Node<T>& o) {
    Node<T>& nx = *o.inputs[0];
    const T *px = nx.value.data(), *y = o.value.data(), *g = o.grad.data();
    T* gx = nx.grad_data();
    const int64_t n = o.shape.numel();
    detail::parallel_for(n, n >= kParallelThreshold, [&](int64_t i) { gx[i] += g[i] * dfdx(px[i], y[i]); });
  });
  return out;
}

}  // namespace

template <typename T>
Tensor<T> add(const Tensor<T>& a, const Tensor<T>& b) {
  return binary_op(
      OpKind::add, a, b, [](T u, T v) { return u + v; }, [](T, T, T) { return T(1); }, [](T, T, T) { return T(1); });
}

template <typename T>
Tensor<T> sub(const Tensor<T>& a, const Tensor<T>& b) {
  return binary_op(
      OpKind::sub, a, b, [](T u, T v) { return u - v; }, [](T, T, T) { return T(1); }, [](T, T, T) { return T(-1); });
}

template <typename T>
Tensor<T> mul(const Tensor<T>& a, const Tensor<T>& b) {
  return binary_op(
      OpKind::mul, a, b, [](T u, T v) { return u * v; }, [](T, T v, T) { return v; }, [](T u, T, T) { return u; });
}

template <typename T>
Tensor<T> div(const Tensor<T>& a, const Tensor<T>& b) {
  // d(u/v)/du = 1/v, d(u/v)/dv = -u/v^2 = -y/v.
  return binary_op(
      OpKind::div, a, b, [](T u, T v) { return u / v; }, [](T, T v, T) { return T(1) / v; },
      [](T, T v, T y) { return -y / v; });
}

template <typename T>
Tensor<T> neg(const Tensor<T>& x) {
  return unary_op(
      OpKind::neg, x, [](T v) { return -v; }, [](T, T) { return T(-1); });
}

template <typename T>
Tensor<T> add_scalar(const Tensor<T>& x, ScalarOf<T> s) {
  return unary_op(
      OpKind::add_scalar, x, [s](T v) { return v + s; }, [](T, T) { return T(1); });
}

template <typename T>
Tensor<T> mul_scalar(const Tensor<T>& x, ScalarOf<T> s) {
  return unary_op(
      OpKind::mul_scalar, x, [s](T v) { return v * s; }, [s](T, T) { return s; });
}

template <typename T>
Tensor<T> exp(const Tensor<T>& x) {
  return unary_op(
      OpKind::exp, x, [](T v) { return std::exp(v); }, [](T, T y) { return y; });
}

template <typename T>
Tensor<T> log(const Tensor<T>& x) {
  return unary_op(
      OpKind::log, x, [](T v) { return std::log(v); }, [](T v, T) { return T(1) / v; });
}

template <typename T>
Tensor<T> sqrt(const Tensor<T>& x) {
  return unary_op(
      OpKind::sqrt, x, [](T v) { return std::sqrt(v); }, [](T, T y) { return T(0.5) / y; });
}

template <typename T>
Tensor<T> pow(const Tensor<T>& x, ScalarOf<T> p) {
  return unary_op(
      OpKind::pow, x, [p](T v) { return std::pow(v, p); }, [p](T v, T) { return p * std::pow(v, p - T(1)); });
}

template <typename T>
Tensor<T> abs(const Tensor<T>& x) {
  return unary_op(
      OpKind::abs, x, [](T v) { return std::abs(v); }, [](T v, T) { return T(v > 0) - T(v < 0); });
}

template <typename T>
Tensor<T> clamp(const Tensor<T>& x, ScalarOf<T> lo, ScalarOf<T> hi) {
  AG_CHECK(lo <= hi, "clamp: lower bound ", lo, " is above the upper bound ", hi);
  return unary_op(
      OpKind::clamp, x, [lo, hi](T v) { return std::min(std::max(v, lo), hi); },
      [lo, hi](T v, T) { return T(v >= lo && v <= hi); });
}

template <typename T>
Tensor<T> relu(const Tensor<T>& x) {
  return unary_op(
      OpKind::relu, x, [](T v) { return v > 0 ? v : T(0); }, [](T v, T) { return T(v > 0); });
}

template <typename T>
Tensor<T> leaky_relu(const Tensor<T>& x, ScalarOf<T> slope) {
  return unary_op(
      OpKind::leaky_relu, x, [slope](T v) { return v > 0 ? v : slope * v; },
      [slope](T v, T) { return v > 0 ? T(1) : slope; });
}

template <typename T>
Tensor<T> gelu(const Tensor<T>& x) {
  // gelu(v) = v Phi(v), Phi the standard normal CDF; gelu'(v) = Phi(v) + v phi(v).
  const T inv_sqrt2 = T(M_SQRT1_2), inv_sqrt_2pi = T(0.5 * M_2_SQRTPI * M_SQRT1_2);
  return unary_op(
      OpKind::gelu, x, [=](T v) { return T(0.5) * v * (T(1) + std::erf(v * inv_sqrt2)); },
      [=](T v, T) { return T(0.5) * (T(1) + std::erf(v * inv_sqrt2)) + v * inv_sqrt_2pi * std::exp(T(-0.5) * v * v); });
}

template <typename T>
Tensor<T> tanh(const Tensor<T>& x) {
  return unary_op(
      OpKind::tanh, x, [](T v) { return std::tanh(v); }, [](T, T y) { return T(1) - y * y; });
}

template <typename T>
Tensor<T> sigmoid(const Tensor<T>& x) {
  return unary_op(
      OpKind::sigmoid, x, [](T v) { return T(1) / (T(1) + std::exp(-v)); }, [](T, T y) { return y * (T(1) - y); });
}

#define AG_INSTANTIATE(T)                                               \
  template Tensor<T> add(const Tensor<T>&, const Tensor<T>&);           \
  template Tensor<T> sub(const Tensor<T>&, const Tensor<T>&);           \
  template Tensor<T> mul(const Tensor<T>&, const Tensor<T>&);           \
  template Tensor<T> div(const Tensor<T>&, const Tensor<T>&);           \
  template Tensor<T> neg(const Tensor<T>&);                             \
  template Tensor<T> add_scalar(const Tensor<T>&, ScalarOf<T>);         \
  template Tensor<T> mul_scalar(const Tensor<T>&, ScalarOf<T>);         \
  template Tensor<T> exp(const Tensor<T>&);                             \
  template Tensor<T> log(const Tensor<T>&);                             \
  template Tensor<T> sqrt(const Tensor<T>&);                            \
  template Tensor<T> pow(const Tensor<T>&, ScalarOf<T>);                \
  template Tensor<T> abs(const Tensor<T>&);                             \
  template Tensor<T> clamp(const Tensor<T>&, ScalarOf<T>, ScalarOf<T>); \
  template Tensor<T> relu(const Tensor<T>&);                            \
  template Tensor<T> leaky_relu(const Tensor<T>&, ScalarOf<T>);         \
  template Tensor<T> gelu(const Tensor<T>&);                            \
  template Tensor<T> tanh(const Tensor<T>&);                            \
  template Tensor<T> sigmoid(const Tensor<T>&);
AG_INSTANTIATE(float)
AG_INSTANTIATE(double)

}  // namespace ag
