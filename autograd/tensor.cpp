#include "autograd/tensor.h"

#include <algorithm>
#include <cstring>
#include <unordered_set>

namespace ag {

template <typename T>
T* Node<T>::grad_data() {
  if (grad.empty() && shape.numel() > 0) {
    grad = Storage<T>(shape.numel());
    std::fill_n(grad.data(), shape.numel(), T(0));
  }
  return grad.data();
}

template <typename T>
Node<T>::~Node() {
  // Unlink the chain of inputs one node at a time instead of recursing through destructors.
  std::vector<std::shared_ptr<Node>> pending = std::move(inputs);
  while (!pending.empty()) {
    std::shared_ptr<Node> n = std::move(pending.back());
    pending.pop_back();
    if (n && n.use_count() == 1) {
      for (auto& in : n->inputs) pending.push_back(std::move(in));
      n->inputs.clear();
    }
  }
}

template <typename T>
Tensor<T> Tensor<T>::empty(const Shape& shape) {
  auto node = std::make_shared<Node<T>>();
  node->shape = shape;
  node->value = Storage<T>(shape.numel());
  return Tensor(std::move(node));
}

template <typename T>
Tensor<T> Tensor<T>::full(const Shape& shape, T value) {
  Tensor t = empty(shape);
  std::fill_n(t.data(), t.numel(), value);
  return t;
}

template <typename T>
Tensor<T> Tensor<T>::zeros(const Shape& shape) {
  return full(shape, T(0));
}

template <typename T>
Tensor<T> Tensor<T>::ones(const Shape& shape) {
  return full(shape, T(1));
}

template <typename T>
Tensor<T> Tensor<T>::scalar(T value) {
  return full(Shape{}, value);
}

template <typename T>
Tensor<T> Tensor<T>::from_values(const Shape& shape, const std::vector<T>& values) {
  AG_CHECK(int64_t(values.size()) == shape.numel(), "Tensor::from_values: ", values.size(), " values for shape ", shape,
           " (which holds ", shape.numel(), ")");
  Tensor t = empty(shape);
  std::copy(values.begin(), values.end(), t.data());
  return t;
}

template <typename T>
Tensor<T> Tensor<T>::randn(const Shape& shape, Rng& rng, T mean, T stddev) {
  Tensor t = empty(shape);
  for (int64_t i = 0; i < t.numel(); ++i) t.data()[i] = mean + stddev * T(rng.normal());
  return t;
}

template <typename T>
Tensor<T> Tensor<T>::uniform(const Shape& shape, Rng& rng, T lo, T hi) {
  Tensor t = empty(shape);
  for (int64_t i = 0; i < t.numel(); ++i) t.data()[i] = T(rng.uniform(lo, hi));
  return t;
}

namespace {
int64_t flat_index(const Shape& shape, std::initializer_list<int64_t> index) {
  AG_CHECK(int(index.size()) == shape.rank(), "Tensor::at: ", index.size(), " indices for a tensor of shape ", shape);
  int64_t flat = 0;
  int axis = 0;
  for (int64_t i : index) {
    AG_CHECK(i >= 0 && i < shape[axis], "Tensor::at: index ", i, " on axis ", axis, " is out of range for shape ",
             shape);
    flat = flat * shape[axis] + i;
    ++axis;
  }
  return flat;
}
}  // namespace

template <typename T>
T& Tensor<T>::at(std::initializer_list<int64_t> index) {
  return data()[flat_index(shape(), index)];
}

template <typename T>
T Tensor<T>::at(std::initializer_list<int64_t> index) const {
  return data()[flat_index(shape(), index)];
}

template <typename T>
T Tensor<T>::item() const {
  AG_CHECK(numel() == 1, "Tensor::item: the tensor has shape ", shape(), ", not one element");
  return data()[0];
}

template <typename T>
Tensor<T>& Tensor<T>::set_requires_grad(bool on) {
  AG_CHECK(op() == OpKind::leaf, "set_requires_grad: only leaves can be marked; this tensor was made by ",
           op_name(op()));
  node().requires_grad = on;
  return *this;
}

template <typename T>
Tensor<T> Tensor<T>::grad() const {
  Tensor g = zeros(shape());
  if (has_grad()) std::copy_n(grad_data(), numel(), g.data());
  return g;
}

template <typename T>
void Tensor<T>::zero_grad() {
  node().grad.reset();
}

template <typename T>
Tensor<T> Tensor<T>::detach() const {
  Tensor t = empty(shape());
  std::copy_n(data(), numel(), t.data());
  return t;
}

namespace {

// Nodes reachable from `root` through nodes that require grad, inputs before users
// (iterative depth-first post-order).
template <typename T>
std::vector<Node<T>*> topological_order(Node<T>* root) {
  std::vector<Node<T>*> order;
  std::unordered_set<Node<T>*> visited;
  std::vector<std::pair<Node<T>*, size_t>> stack;  // node, index of the next input to visit
  stack.push_back({root, 0});
  visited.insert(root);
  while (!stack.empty()) {
    auto& [node, next] = stack.back();
    if (next < node->inputs.size()) {
      Node<T>* in = node->inputs[next++].get();
      if (in->requires_grad && visited.insert(in).second) stack.push_back({in, 0});
    } else {
      order.push_back(node);
      stack.pop_back();
    }
  }
  return order;
}

template <typename T>
void run_backward(Node<T>& root, const T* upstream) {
  AG_CHECK(root.requires_grad,
           "backward: this tensor does not require grad (no input of the ops that "
           "made it requires one, or it was made under NoGradGuard)");
  std::vector<Node<T>*> order = topological_order(&root);
  for (Node<T>* n : order)
    AG_CHECK(!n->consumed, "backward: the graph (at an op '", op_name(n->op),
             "') was already released by an earlier backward; build it again to get new gradients");
  T* g = root.grad_data();
  const int64_t n = root.shape.numel();
  for (int64_t i = 0; i < n; ++i) g[i] += upstream ? upstream[i] : T(1);
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    Node<T>& n = **it;
    if (n.op == OpKind::leaf) continue;
    AG_CHECK(bool(n.backward), "backward: op '", op_name(n.op), "' has no backward");
    n.grad_data();  // an output that received no gradient contributes zeros
    n.backward(n);
    // Release this node's closure, saved buffers and gradient at once, so that peak memory is the
    // activations plus the gradients still in flight, not plus all of them. Its inputs stay until
    // the end: they keep the nodes of `order` alive.
    n.backward = nullptr;
    n.saved.clear();
    n.grad.reset();
    n.consumed = true;
  }
  for (Node<T>* n : order) n->inputs.clear();
}

}  // namespace

template <typename T>
void Tensor<T>::backward() {
  AG_CHECK(numel() == 1, "backward: called without an upstream gradient on a tensor of shape ", shape(),
           "; only a one-element tensor has an implicit gradient of 1, so pass one of shape ", shape());
  run_backward<T>(node(), nullptr);
}

template <typename T>
void Tensor<T>::backward(const Tensor& upstream) {
  AG_CHECK(upstream.shape() == shape(), "backward: the upstream gradient has shape ", upstream.shape(),
           " but the tensor has shape ", shape());
  run_backward<T>(node(), upstream.data());
}

namespace {
thread_local bool g_grad_enabled = true;
}

bool grad_enabled() { return g_grad_enabled; }
NoGradGuard::NoGradGuard() : previous_(g_grad_enabled) { g_grad_enabled = false; }
NoGradGuard::~NoGradGuard() { g_grad_enabled = previous_; }
GradGuard::GradGuard() : previous_(g_grad_enabled) { g_grad_enabled = true; }
GradGuard::~GradGuard() { g_grad_enabled = previous_; }

template <typename T>
void record(Tensor<T>& out, OpKind kind, const std::vector<const Tensor<T>*>& inputs,
            std::function<void(Node<T>&)>& backward) {
  if (!g_grad_enabled) return;
  bool any = false;
  for (const Tensor<T>* in : inputs) any = any || (in->defined() && in->requires_grad());
  if (!any) return;
  Node<T>& n = out.node();
  n.requires_grad = true;
  n.op = kind;
  for (const Tensor<T>* in : inputs)
    if (in->defined()) n.inputs.push_back(in->node_ptr());
  n.backward = std::move(backward);
}

template <typename T>
void record(Tensor<T>& out, OpKind kind, std::initializer_list<const Tensor<T>*> inputs,
            std::function<void(Node<T>&)> backward) {
  record(out, kind, std::vector<const Tensor<T>*>(inputs), backward);
}

template <typename T>
void record(Tensor<T>& out, OpKind kind, const std::vector<Tensor<T>>& inputs, std::function<void(Node<T>&)> backward) {
  std::vector<const Tensor<T>*> ptrs;
  for (const Tensor<T>& t : inputs) ptrs.push_back(&t);
  record(out, kind, ptrs, backward);
}

#define AG_INSTANTIATE(T)                                                                                              \
  template struct Node<T>;                                                                                             \
  template class Tensor<T>;                                                                                            \
  template void record<T>(Tensor<T>&, OpKind, std::initializer_list<const Tensor<T>*>, std::function<void(Node<T>&)>); \
  template void record<T>(Tensor<T>&, OpKind, const std::vector<Tensor<T>>&, std::function<void(Node<T>&)>);
AG_INSTANTIATE(float)
AG_INSTANTIATE(double)

}  // namespace ag
