// Matrix products through Eigen's GEMM, transposes and cross products.
#include "autograd/gemm.h"
#include "autograd/ops.h"
#include "autograd/parallel.h"
#include "autograd/walk.h"

namespace ag {
namespace {

using detail::gemm;

// For every batch of the broadcast batch shape, the matrix index into a and into b.
struct BatchPlan {
  Shape batch;
  std::vector<int64_t> ia, ib;
  bool a_unique = true, b_unique = true;  // no matrix of a (of b) is used by two batches
};

BatchPlan plan_batches(const Shape& a, const Shape& b) {
  std::vector<int64_t> da = a.dims(), db = b.dims();
  Shape ba(std::vector<int64_t>(da.begin(), da.end() - 2)), bb(std::vector<int64_t>(db.begin(), db.end() - 2));
  BatchPlan p;
  p.batch = broadcast_shapes(ba, bb, "matmul");
  std::array<detail::Strides, 2> s{broadcast_strides(ba, p.batch), broadcast_strides(bb, p.batch)};
  detail::walk(p.batch, s, [&](int64_t, const std::array<int64_t, 2>& o) {
    p.ia.push_back(o[0]);
    p.ib.push_back(o[1]);
  });
  p.a_unique = ba.numel() == p.batch.numel();
  p.b_unique = bb.numel() == p.batch.numel();
  return p;
}

}  // namespace

template <typename T>
Tensor<T> matmul(const Tensor<T>& a, const Tensor<T>& b) {
  AG_CHECK(a.rank() >= 2 && b.rank() >= 2, "matmul: both operands need rank 2 or more, got shapes ", a.shape(), " and ",
           b.shape());
  const int64_t M = a.dim(-2), K = a.dim(-1), N = b.dim(-1);
  AG_CHECK(b.dim(-2) == K, "matmul: inner dimensions differ in shapes ", a.shape(), " and ", b.shape());
  BatchPlan plan = plan_batches(a.shape(), b.shape());
  std::vector<int64_t> dims = plan.batch.dims();
  dims.push_back(M);
  dims.push_back(N);
  Tensor<T> out = Tensor<T>::empty(Shape(dims));
  const int64_t nb = plan.batch.numel();
  const T *pa = a.data(), *pb = b.data();
  T* pc = out.data();
  detail::parallel_for(nb, nb > 1 && nb * M * N * K >= (int64_t(1) << 16), [&](int64_t i) {
    gemm(pc + i * M * N, pa + plan.ia[i] * M * K, pb + plan.ib[i] * K * N, M, N, K, false, false, false, nb == 1);
  });
  // dA = G B^T, dB = A^T G per batch; a broadcast operand sums over the batches that used it.
  record<T>(out, OpKind::matmul, {&a, &b}, [plan = std::move(plan), M, N, K](Node<T>& o) {
    Node<T>& na = *o.inputs[0];
    Node<T>& nb_ = *o.inputs[1];
    const int64_t nb = plan.batch.numel();
    const T *pa = na.value.data(), *pb = nb_.value.data(), *g = o.grad.data();
    const bool big = nb * M * N * K >= (int64_t(1) << 16);
    if (na.requires_grad) {
      T* ga = na.grad_data();
      detail::parallel_for(nb, nb > 1 && plan.a_unique && big, [&](int64_t i) {
        gemm(ga + plan.ia[i] * M * K, g + i * M * N, pb + plan.ib[i] * K * N, M, K, N, false, true, true, nb == 1);
      });
    }
    if (nb_.requires_grad) {
      T* gb = nb_.grad_data();
      detail::parallel_for(nb, nb > 1 && plan.b_unique && big, [&](int64_t i) {
        gemm(gb + plan.ib[i] * K * N, pa + plan.ia[i] * M * K, g + i * M * N, K, N, M, true, false, true, nb == 1);
      });
    }
  });
  return out;
}

template <typename T>
Tensor<T> transpose(const Tensor<T>& x) {
  AG_CHECK(x.rank() >= 2, "transpose: needs rank 2 or more, got shape ", x.shape());
  const int64_t M = x.dim(-2), N = x.dim(-1), nb = x.numel() / std::max<int64_t>(M * N, 1);
  std::vector<int64_t> dims = x.shape().dims();
  std::swap(dims[dims.size() - 1], dims[dims.size() - 2]);
  Tensor<T> out = Tensor<T>::empty(Shape(dims));
  const T* px = x.data();
  T* y = out.data();
  for (int64_t b = 0; b < nb; ++b)
    for (int64_t i = 0; i < M; ++i)
      for (int64_t j = 0; j < N; ++j) y[(b * N + j) * M + i] = px[(b * M + i) * N + j];
  record<T>(out, OpKind::transpose, {&x}, [M, N, nb](Node<T>& o) {
    T* gx = o.inputs[0]->grad_data();
    const T* g = o.grad.data();
    for (int64_t b = 0; b < nb; ++b)
      for (int64_t i = 0; i < M; ++i)
        for (int64_t j = 0; j < N; ++j) gx[(b * M + i) * N + j] += g[(b * N + j) * M + i];
  });
  return out;
}

template <typename T>
Tensor<T> cross(const Tensor<T>& a, const Tensor<T>& b, int axis) {
  AG_CHECK(a.shape() == b.shape(), "cross: shapes ", a.shape(), " and ", b.shape(), " differ");
  const int ax = a.shape().normalize_axis(axis, "cross");
  AG_CHECK(a.shape()[ax] == 3, "cross: axis ", axis, " of shape ", a.shape(), " has size ", a.shape()[ax], ", not 3");
  const detail::AxisView v = detail::axis_view(a.shape(), ax);
  Tensor<T> out = Tensor<T>::empty(a.shape());
  // c = u x v for the 3-vectors at (o, ., i), stride `inner` apart.
  auto cross3 = [](const T* u, const T* w, T* c, int64_t s, bool accumulate) {
    T c0 = u[s] * w[2 * s] - u[2 * s] * w[s];
    T c1 = u[2 * s] * w[0] - u[0] * w[2 * s];
    T c2 = u[0] * w[s] - u[s] * w[0];
    if (accumulate)
      c[0] += c0, c[s] += c1, c[2 * s] += c2;
    else
      c[0] = c0, c[s] = c1, c[2 * s] = c2;
  };
  for (int64_t o = 0; o < v.outer; ++o)
    for (int64_t i = 0; i < v.inner; ++i) {
      const int64_t at = o * 3 * v.inner + i;
      cross3(a.data() + at, b.data() + at, out.data() + at, v.inner, false);
    }
  // (a x b).g = a.(b x g) = b.(g x a): da = b x g, db = g x a.
  record<T>(out, OpKind::cross, {&a, &b}, [v, cross3](Node<T>& o) {
    Node<T>& na = *o.inputs[0];
    Node<T>& nb = *o.inputs[1];
    const T* g = o.grad.data();
    for (int64_t outer = 0; outer < v.outer; ++outer)
      for (int64_t i = 0; i < v.inner; ++i) {
        const int64_t at = outer * 3 * v.inner + i;
        if (na.requires_grad) cross3(nb.value.data() + at, g + at, na.grad_data() + at, v.inner, true);
        if (nb.requires_grad) cross3(g + at, na.value.data() + at, nb.grad_data() + at, v.inner, true);
      }
  });
  return out;
}

#define AG_INSTANTIATE(T)                                        \
  template Tensor<T> matmul(const Tensor<T>&, const Tensor<T>&); \
  template Tensor<T> transpose(const Tensor<T>&);                \
  template Tensor<T> cross(const Tensor<T>&, const Tensor<T>&, int);
AG_INSTANTIATE(float)
AG_INSTANTIATE(double)

}  // namespace ag
