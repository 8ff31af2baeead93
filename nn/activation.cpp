#include "nn/activation.h"

namespace nn {

Activation activation_from_name(const std::string& name) {
  for (Activation a : {Activation::none, Activation::relu, Activation::gelu, Activation::leaky_relu, Activation::tanh})
    if (name == activation_name(a)) return a;
  ag::fail("unknown activation '", name, "' (expected relu, gelu, leaky_relu, tanh or none)");
}

const char* activation_name(Activation a) {
  switch (a) {
    case Activation::none:
      return "none";
    case Activation::relu:
      return "relu";
    case Activation::gelu:
      return "gelu";
    case Activation::leaky_relu:
      return "leaky_relu";
    case Activation::tanh:
      return "tanh";
  }
  return "none";
}

}  // namespace nn
