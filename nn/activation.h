#pragma once
// The activations layers can be configured with.

#include <string>

#include "autograd/ops.h"

namespace nn {

enum class Activation { none, relu, gelu, leaky_relu, tanh };

// leaky_relu uses slope 0.2 (the discriminator's; docs/DESIGN.md section 5).
template <typename T>
ag::Tensor<T> activate(const ag::Tensor<T>& x, Activation a) {
  switch (a) {
    case Activation::none:
      return x;
    case Activation::relu:
      return ag::relu(x);
    case Activation::gelu:
      return ag::gelu(x);
    case Activation::leaky_relu:
      return ag::leaky_relu(x, T(0.2));
    case Activation::tanh:
      return ag::tanh(x);
  }
  return x;
}

// "relu", "gelu", "leaky_relu", "tanh", "none"; fails naming the string otherwise.
Activation activation_from_name(const std::string& name);
const char* activation_name(Activation a);

}  // namespace nn
