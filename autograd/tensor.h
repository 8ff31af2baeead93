#pragma once
// Tensor<T>: a dense, contiguous, row-major array of rank 0 to 6 with reverse-mode autograd.
//
// A Tensor is a shared handle to a Node of the define-by-run graph: copying a Tensor copies the
// handle, not the data. Each op computes its result and records one backward closure on the
// result's node (see record() below); backward() walks the graph in reverse topological order
// with an explicit stack and calls those closures, which accumulate (+=) into their inputs'
// gradients. T is float (training, inference) or double (gradient checks).

#include <functional>
#include <initializer_list>
#include <memory>
#include <vector>

#include "autograd/check.h"
#include "autograd/op_kind.h"
#include "autograd/rng.h"
#include "autograd/shape.h"
#include "autograd/storage.h"

namespace ag {

template <typename T>
struct Node {
  Shape shape;
  Storage<T> value;
  Storage<T> grad;  // empty until something accumulates into it
  bool requires_grad = false;
  bool consumed = false;  // a backward pass has already run through this node and released it
  OpKind op = OpKind::leaf;
  std::vector<std::shared_ptr<Node>> inputs;
  std::vector<Storage<T>> saved;  // buffers the backward closure needs besides inputs and value
  // Reads this node's grad and accumulates into its inputs' grads. Must never capture a
  // handle to its own node (that would be a reference cycle).
  std::function<void(Node&)> backward;

  // The gradient buffer, allocated and zeroed on first use.
  T* grad_data();
  ~Node();  // iterative, so that destroying a long chain does not overflow the stack
};

template <typename T>
class Tensor {
 public:
  Tensor() = default;  // undefined (for optional arguments such as a missing bias)
  explicit Tensor(std::shared_ptr<Node<T>> node) : node_(std::move(node)) {}

  // Construction. `empty` leaves the values uninitialised.
  static Tensor empty(const Shape& shape);
  static Tensor zeros(const Shape& shape);
  static Tensor ones(const Shape& shape);
  static Tensor full(const Shape& shape, T value);
  static Tensor scalar(T value);
  static Tensor from_values(const Shape& shape, const std::vector<T>& values);
  // Normal(mean, stddev) and Uniform[lo, hi) from a seeded generator (reproducible).
  static Tensor randn(const Shape& shape, Rng& rng, T mean = 0, T stddev = 1);
  static Tensor uniform(const Shape& shape, Rng& rng, T lo, T hi);

  bool defined() const { return node_ != nullptr; }
  const Shape& shape() const { return node().shape; }
  int rank() const { return shape().rank(); }
  int64_t dim(int axis) const { return shape()[shape().normalize_axis(axis, "dim")]; }
  int64_t numel() const { return shape().numel(); }

  T* data() { return node().value.data(); }
  const T* data() const { return node().value.data(); }
  std::vector<T> to_vector() const { return {data(), data() + numel()}; }
  // Element access with bounds checks, for tests and small glue code: t.at({i, j}).
  T& at(std::initializer_list<int64_t> index);
  T at(std::initializer_list<int64_t> index) const;
  T item() const;  // the value of a one-element tensor

  // Autograd.
  bool requires_grad() const { return node().requires_grad; }
  Tensor& set_requires_grad(bool on = true);  // leaves only
  bool has_grad() const { return !node().grad.empty(); }
  const T* grad_data() const { return node().grad.empty() ? nullptr : node().grad.data(); }
  T* grad_data() { return node().grad_data(); }
  Tensor grad() const;  // a copy of the gradient (zeros when none has accumulated), no graph
  void zero_grad();     // drops the gradient; the next accumulation starts from zero
  // Backpropagates from this tensor: from a one-element tensor with upstream gradient 1, or
  // from any tensor with the upstream gradient given (same shape). Leaves keep their gradients;
  // the graph is released (a second backward through it is an error, not a doubled gradient).
  void backward();
  void backward(const Tensor& upstream);
  Tensor detach() const;  // the same values in a new leaf without history
  OpKind op() const { return node().op; }

  Node<T>& node() const {
    AG_CHECK(node_, "Tensor: use of an undefined tensor");
    return *node_;
  }
  const std::shared_ptr<Node<T>>& node_ptr() const { return node_; }

 private:
  std::shared_ptr<Node<T>> node_;
};

// Gradient recording is on by default; a NoGradGuard turns it off in its scope (inference,
// optimiser updates). Per thread.
bool grad_enabled();
class NoGradGuard {
 public:
  NoGradGuard();
  ~NoGradGuard();
  NoGradGuard(const NoGradGuard&) = delete;
  NoGradGuard& operator=(const NoGradGuard&) = delete;

 private:
  bool previous_;
};

// Turns gradient recording back on in its scope, whatever the caller's mode (the recomputation
// in ag::checkpoint's backward must record). Per thread.
class GradGuard {
 public:
  GradGuard();
  ~GradGuard();
  GradGuard(const GradGuard&) = delete;
  GradGuard& operator=(const GradGuard&) = delete;

 private:
  bool previous_;
};

// Records op `kind` on `out` with its inputs and backward closure, when grad mode is on and at
// least one input requires a gradient. Undefined inputs (optional arguments) are skipped.
template <typename T>
void record(Tensor<T>& out, OpKind kind, std::initializer_list<const Tensor<T>*> inputs,
            std::function<void(Node<T>&)> backward);
template <typename T>
void record(Tensor<T>& out, OpKind kind, const std::vector<Tensor<T>>& inputs, std::function<void(Node<T>&)> backward);

// Parallel loops over this many elements or more use OpenMP.
inline constexpr int64_t kParallelThreshold = 1 << 15;

}  // namespace ag
