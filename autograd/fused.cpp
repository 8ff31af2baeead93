// Fused ops: each is one node with a hand-written backward, where composing smaller ops would
// make the graph larger and the numerics worse (softmax, layer_norm, linear, cosine).
#include <algorithm>
#include <cmath>

#include "autograd/gemm.h"
#include "autograd/ops.h"
#include "autograd/parallel.h"
#include "autograd/walk.h"

namespace ag {
namespace {

// Rows of a tensor seen as [R, D] over its last axis. Callers copy the fields into named
// constants rather than a structured binding: clang before 16 cannot capture bindings in lambdas,
// and the fuzz and ThreadSanitizer builds use clang 14.
struct Rows {
  int64_t R, D;
};
template <typename T>
Rows rows_of(const Tensor<T>& x, const char* op) {
  AG_CHECK(x.rank() >= 1, op, ": needs rank 1 or more, got shape ", x.shape());
  const int64_t D = x.dim(-1);
  return {D ? x.numel() / D : 0, D};
}

template <typename T>
Tensor<T> softmax_impl(OpKind kind, const Tensor<T>& x) {
  const bool log_form = kind == OpKind::log_softmax;
  const Rows rows = rows_of(x, op_name(kind).data());
  const int64_t R = rows.R, D = rows.D;
  Tensor<T> out = Tensor<T>::empty(x.shape());
  const T* px = x.data();
  T* y = out.data();
  detail::parallel_for(R, x.numel() >= kParallelThreshold, [&](int64_t r) {
    const T* xr = px + r * D;
    T* yr = y + r * D;
    const T top = *std::max_element(xr, xr + D);
    T total = 0;
    for (int64_t j = 0; j < D; ++j) total += std::exp(xr[j] - top);
    if (log_form) {
      const T log_total = std::log(total) + top;
      for (int64_t j = 0; j < D; ++j) yr[j] = xr[j] - log_total;
    } else {
      for (int64_t j = 0; j < D; ++j) yr[j] = std::exp(xr[j] - top) / total;
    }
  });
  // softmax: dx = y (g - sum(g y)); log_softmax: dx = g - exp(y) sum(g).
  record<T>(out, kind, {&x}, [R, D, log_form](Node<T>& o) {
    T* gx = o.inputs[0]->grad_data();
    const T *y = o.value.data(), *g = o.grad.data();
    detail::parallel_for(R, R * D >= kParallelThreshold, [&](int64_t r) {
      const T *yr = y + r * D, *gr = g + r * D;
      T* gxr = gx + r * D;
      T acc = 0;
      if (log_form) {
        for (int64_t j = 0; j < D; ++j) acc += gr[j];
        for (int64_t j = 0; j < D; ++j) gxr[j] += gr[j] - std::exp(yr[j]) * acc;
      } else {
        for (int64_t j = 0; j < D; ++j) acc += gr[j] * yr[j];
        for (int64_t j = 0; j < D; ++j) gxr[j] += yr[j] * (gr[j] - acc);
      }
    });
  });
  return out;
}

}  // namespace

template <typename T>
Tensor<T> softmax(const Tensor<T>& x) {
  return softmax_impl(OpKind::softmax, x);
}

template <typename T>
Tensor<T> log_softmax(const Tensor<T>& x) {
  return softmax_impl(OpKind::log_softmax, x);
}

template <typename T>
Tensor<T> layer_norm(const Tensor<T>& x, const Tensor<T>& gamma, const Tensor<T>& beta, ScalarOf<T> eps) {
  const Rows rows = rows_of(x, "layer_norm");
  const int64_t R = rows.R, D = rows.D;
  AG_CHECK(gamma.shape() == Shape({D}) && beta.shape() == Shape({D}), "layer_norm: gamma ", gamma.shape(), " and beta ",
           beta.shape(), " must both be [", D, "] for input ", x.shape());
  Tensor<T> out = Tensor<T>::empty(x.shape());
  Storage<T> xhat(x.numel()), rstd(R);  // normalised input and 1 / sqrt(var + eps) per row
  const T *px = x.data(), *pg = gamma.data(), *pb = beta.data();
  T *y = out.data(), *ph = xhat.data(), *ps = rstd.data();
  detail::parallel_for(R, x.numel() >= kParallelThreshold, [&](int64_t r) {
    const T* xr = px + r * D;
    T mu = 0, var = 0;
    for (int64_t j = 0; j < D; ++j) mu += xr[j];
    mu /= T(D);
    for (int64_t j = 0; j < D; ++j) var += (xr[j] - mu) * (xr[j] - mu);
    ps[r] = T(1) / std::sqrt(var / T(D) + T(eps));
    for (int64_t j = 0; j < D; ++j) {
      ph[r * D + j] = (xr[j] - mu) * ps[r];
      y[r * D + j] = ph[r * D + j] * pg[j] + pb[j];
    }
  });
  // With h = xhat and dh = g gamma: dx = rstd (dh - mean(dh) - h mean(dh h)),
  // dgamma = sum_rows g h, dbeta = sum_rows g.
  record<T>(out, OpKind::layer_norm, {&x, &gamma, &beta}, [R, D](Node<T>& o) {
    Node<T>&nx = *o.inputs[0], &ng = *o.inputs[1], &nb = *o.inputs[2];
    const T *g = o.grad.data(), *ph = o.saved[0].data(), *ps = o.saved[1].data(), *pg = ng.value.data();
    if (nx.requires_grad) {
      T* gx = nx.grad_data();
      detail::parallel_for(R, R * D >= kParallelThreshold, [&](int64_t r) {
        T mean_dh = 0, mean_dhh = 0;
        for (int64_t j = 0; j < D; ++j) {
          const T dh = g[r * D + j] * pg[j];
          mean_dh += dh;
          mean_dhh += dh * ph[r * D + j];
        }
        mean_dh /= T(D);
        mean_dhh /= T(D);
        for (int64_t j = 0; j < D; ++j)
          gx[r * D + j] += ps[r] * (g[r * D + j] * pg[j] - mean_dh - ph[r * D + j] * mean_dhh);
      });
    }
    if (ng.requires_grad) {
      T* gg = ng.grad_data();
      for (int64_t r = 0; r < R; ++r)
        for (int64_t j = 0; j < D; ++j) gg[j] += g[r * D + j] * ph[r * D + j];
    }
    if (nb.requires_grad) {
      T* gb = nb.grad_data();
      for (int64_t r = 0; r < R; ++r)
        for (int64_t j = 0; j < D; ++j) gb[j] += g[r * D + j];
    }
  });
  if (out.requires_grad()) {
    out.node().saved.push_back(std::move(xhat));
    out.node().saved.push_back(std::move(rstd));
  }
  return out;
}

template <typename T>
Tensor<T> linear(const Tensor<T>& x, const Tensor<T>& W, const Tensor<T>& b) {
  const Rows rows = rows_of(x, "linear");
  const int64_t R = rows.R, I = rows.D;
  AG_CHECK(W.rank() == 2 && W.dim(1) == I, "linear: weight of shape ", W.shape(), " does not fit input ", x.shape(),
           " (expected [out, ", I, "])");
  const int64_t O = W.dim(0);
  AG_CHECK(!b.defined() || b.shape() == Shape({O}), "linear: bias of shape ", b.shape(), " does not fit weight ",
           W.shape(), " (expected [", O, "])");
  std::vector<int64_t> dims = x.shape().dims();
  dims.back() = O;
  Tensor<T> out = Tensor<T>::empty(Shape(dims));
  T* y = out.data();
  detail::gemm(y, x.data(), W.data(), R, O, I, false, true, false, true);
  if (b.defined()) {
    const T* pb = b.data();
    detail::parallel_for(R, R * O >= kParallelThreshold, [&](int64_t r) {
      for (int64_t j = 0; j < O; ++j) y[r * O + j] += pb[j];
    });
  }
  // dx = G W, dW = G^T x, db = sum_rows G.
  record<T>(out, OpKind::linear, {&x, &W, &b}, [R = R, I = I, O](Node<T>& o) {
    Node<T>&nx = *o.inputs[0], &nw = *o.inputs[1];
    const T* g = o.grad.data();
    if (nx.requires_grad) detail::gemm(nx.grad_data(), g, nw.value.data(), R, I, O, false, false, true, true);
    if (nw.requires_grad) detail::gemm(nw.grad_data(), g, nx.value.data(), O, I, R, true, false, true, true);
    if (o.inputs.size() > 2 && o.inputs[2]->requires_grad) {
      T* gb = o.inputs[2]->grad_data();
      for (int64_t r = 0; r < R; ++r)
        for (int64_t j = 0; j < O; ++j) gb[j] += g[r * O + j];
    }
  });
  return out;
}

template <typename T>
Tensor<T> cosine_similarity(const Tensor<T>& a, const Tensor<T>& b, int axis, ScalarOf<T> eps) {
  AG_CHECK(a.shape() == b.shape(), "cosine_similarity: shapes ", a.shape(), " and ", b.shape(), " differ");
  const int ax = a.shape().normalize_axis(axis, "cosine_similarity");
  const detail::AxisView v = detail::axis_view(a.shape(), ax);
  Tensor<T> out = Tensor<T>::empty(detail::reduced_shape(a.shape(), ax, false));
  Storage<T> norms(2 * v.outer * v.inner);  // max(|a|, eps), max(|b|, eps) per vector
  const T *pa = a.data(), *pb = b.data();
  T *y = out.data(), *pn = norms.data();
  for (int64_t oi = 0; oi < v.outer * v.inner; ++oi) {
    const int64_t base = (oi / v.inner) * v.n * v.inner + oi % v.inner;
    T dot = 0, aa = 0, bb = 0;
    for (int64_t k = 0; k < v.n; ++k) {
      const T u = pa[base + k * v.inner], w = pb[base + k * v.inner];
      dot += u * w, aa += u * u, bb += w * w;
    }
    pn[2 * oi] = std::max(std::sqrt(aa), T(eps));
    pn[2 * oi + 1] = std::max(std::sqrt(bb), T(eps));
    y[oi] = dot / (pn[2 * oi] * pn[2 * oi + 1]);
  }
  // y = a.b / (na nb): dy/da = b / (na nb) - y a / na^2 (the second term only where |a| > eps,
  // elsewhere na is the constant eps); symmetrically for b.
  record<T>(out, OpKind::cosine_similarity, {&a, &b}, [v, eps](Node<T>& o) {
    Node<T>&na = *o.inputs[0], &nb = *o.inputs[1];
    const T *pa = na.value.data(), *pb = nb.value.data(), *y = o.value.data(), *g = o.grad.data();
    const T* pn = o.saved[0].data();
    T* ga = na.requires_grad ? na.grad_data() : nullptr;
    T* gb = nb.requires_grad ? nb.grad_data() : nullptr;
    for (int64_t oi = 0; oi < v.outer * v.inner; ++oi) {
      const int64_t base = (oi / v.inner) * v.n * v.inner + oi % v.inner;
      const T n_a = pn[2 * oi], n_b = pn[2 * oi + 1], inv = T(1) / (n_a * n_b);
      const T ca = n_a > T(eps) ? y[oi] / (n_a * n_a) : T(0), cb = n_b > T(eps) ? y[oi] / (n_b * n_b) : T(0);
      for (int64_t k = 0; k < v.n; ++k) {
        const int64_t at = base + k * v.inner;
        if (ga) ga[at] += g[oi] * (pb[at] * inv - ca * pa[at]);
        if (gb) gb[at] += g[oi] * (pa[at] * inv - cb * pb[at]);
      }
    }
  });
  if (out.requires_grad()) out.node().saved.push_back(std::move(norms));
  return out;
}

#define AG_INSTANTIATE(T)                                                                           \
  template Tensor<T> softmax(const Tensor<T>&);                                                     \
  template Tensor<T> log_softmax(const Tensor<T>&);                                                 \
  template Tensor<T> layer_norm(const Tensor<T>&, const Tensor<T>&, const Tensor<T>&, ScalarOf<T>); \
  template Tensor<T> linear(const Tensor<T>&, const Tensor<T>&, const Tensor<T>&);                  \
  template Tensor<T> cosine_similarity(const Tensor<T>&, const Tensor<T>&, int, ScalarOf<T>);
AG_INSTANTIATE(float)
AG_INSTANTIATE(double)

}  // namespace ag
