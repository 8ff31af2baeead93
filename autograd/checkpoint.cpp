// ag::checkpoint: recompute instead of remember (see ops.h).
#include <algorithm>

#include "autograd/ops.h"

namespace ag {

template <typename T>
Tensor<T> checkpoint(const std::function<Tensor<T>(const std::vector<Tensor<T>>&)>& f,
                     const std::vector<Tensor<T>>& inputs, const std::vector<Tensor<T>>& captured) {
  for (const Tensor<T>& x : inputs) AG_CHECK(x.defined(), "checkpoint: an input is undefined");
  Tensor<T> out;
  {
    NoGradGuard no_graph;
    out = f(inputs);
  }
  std::vector<Tensor<T>> recorded = inputs;
  recorded.insert(recorded.end(), captured.begin(), captured.end());
  // The closure keeps f (and what f captured), never a handle to its own node.
  record<T>(out, OpKind::checkpoint, recorded, [f, count = inputs.size()](Node<T>& n) {
    GradGuard recording;
    std::vector<Tensor<T>> again;
    for (size_t k = 0; k < count; ++k) {
      Tensor<T> x = Tensor<T>(n.inputs[k]).detach();
      if (n.inputs[k]->requires_grad) x.set_requires_grad();
      again.push_back(x);
    }
    Tensor<T> y = f(again);
    AG_CHECK(y.shape() == n.shape, "checkpoint: the recomputation gave shape ", y.shape(), ", the forward ", n.shape);
    if (!y.requires_grad()) return;  // nothing f computed depends on a gradient-taking tensor
    Tensor<T> upstream = Tensor<T>::empty(n.shape);
    std::copy_n(n.grad.data(), n.shape.numel(), upstream.data());
    y.backward(upstream);
    for (size_t k = 0; k < count; ++k) {
      if (!again[k].has_grad()) continue;
      const T* g = again[k].grad_data();
      T* into = n.inputs[k]->grad_data();
      const int64_t size = n.inputs[k]->shape.numel();
      for (int64_t i = 0; i < size; ++i) into[i] += g[i];
    }
  });
  return out;
}

#define AG_INSTANTIATE(T)                                                                                        \
  template Tensor<T> checkpoint<T>(const std::function<Tensor<T>(const std::vector<Tensor<T>>&)>&,              \
                                   const std::vector<Tensor<T>>&, const std::vector<Tensor<T>>&);
AG_INSTANTIATE(float)
AG_INSTANTIATE(double)

}  // namespace ag
