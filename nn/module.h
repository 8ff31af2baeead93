#pragma once
// Module<T>: the base of every layer. A module owns named parameters and named child modules,
// so that every parameter has a dotted path name ("dmi.left_arm.per_sensor.2.weight") by which
// optimisers, checkpoints and the PyTorch parity tests address it (never by position).
//
// Modules are neither copyable nor movable: children and parameters are registered by address.
// A module holds members (Linear fc1_;) or owns children in vectors of unique_ptr.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "autograd/ops.h"

namespace nn {

using ag::Tensor;

template <typename T>
class Module {
 public:
  Module() = default;
  Module(const Module&) = delete;
  Module& operator=(const Module&) = delete;
  virtual ~Module() = default;

  // Every parameter of this module and its descendants, depth-first in registration order.
  std::vector<std::pair<std::string, Tensor<T>*>> named_parameters();
  void visit_parameters(const std::function<void(const std::string& name, Tensor<T>& p)>& visit);
  // The parameter of that full name; fails naming it when there is none.
  Tensor<T>& parameter(const std::string& name);
  int64_t parameter_count();
  void zero_grad();

  // Reseeds every random generator of this module and its descendants (dropout) from `seed` and
  // each one's path, so that a training step's randomness depends only on (seed, step): resuming
  // from a checkpoint then replays the same masks.
  void reseed(uint64_t seed);

  // Train mode (the default) turns dropout on; eval mode off. Applies to all descendants.
  void train(bool on = true);
  void eval() { train(false); }
  bool is_training() const { return training_; }

 protected:
  // A module with its own generator overrides this (Dropout).
  virtual void reseed_self(uint64_t) {}
  // Registers a leaf parameter (marked requires_grad) under `name`.
  void register_parameter(const std::string& name, Tensor<T>* p);
  void register_module(const std::string& name, Module* child);

 private:
  void visit(const std::string& prefix, const std::function<void(const std::string&, Tensor<T>&)>& f);
  std::vector<std::pair<std::string, Tensor<T>*>> parameters_;
  std::vector<std::pair<std::string, Module*>> children_;
  bool training_ = true;
};

}  // namespace nn
