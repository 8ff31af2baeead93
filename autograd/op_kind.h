#pragma once
// Every differentiable op of autograd/, listed once. A node of the graph records the kind of
// the op that made it, so an op cannot exist without being listed here, and the test suite
// checks that each one listed has a gradient check (tests/autograd/test_op_coverage.cpp).

#include <string_view>

#define AG_FOR_EACH_OP(X)                                                                                             \
  /* element-wise */                                                                                                  \
  X(add)                                                                                                              \
  X(sub) X(mul) X(div) X(neg) X(add_scalar) X(mul_scalar) X(exp) X(log) X(sqrt) X(pow) X(abs) X(clamp) X(relu)        \
      X(leaky_relu) X(gelu) X(tanh) X(sigmoid)          /* reductions */                                              \
      X(sum) X(mean) X(max) X(min) X(norm) X(normalize) /* linear algebra */                                          \
      X(matmul) X(transpose) X(cross)                   /* shape */                                                   \
      X(reshape) X(permute) X(slice) X(concat) X(stack) X(index_select) X(concat_rows) X(gather) X(masked_fill) X(where) /* fused */ \
      X(softmax) X(log_softmax) X(layer_norm) X(linear) X(cosine_similarity) X(checkpoint) X(block_pointnet)                      \
  /* kinematics */                                                                             \
  X(forward_kinematics) X(skin) X(solve3) X(relative_in_frame) X(axis_angle_to_matrix)

namespace ag {

enum class OpKind {
  leaf,  // a tensor made by the user, not by an op
#define AG_OP_ENUM(name) name,
  AG_FOR_EACH_OP(AG_OP_ENUM)
#undef AG_OP_ENUM
};

inline constexpr OpKind kAllOps[] = {
#define AG_OP_LIST(name) OpKind::name,
    AG_FOR_EACH_OP(AG_OP_LIST)
#undef AG_OP_LIST
};

inline std::string_view op_name(OpKind kind) {
  switch (kind) {
    case OpKind::leaf:
      return "leaf";
#define AG_OP_NAME(name) \
  case OpKind::name:     \
    return #name;
      AG_FOR_EACH_OP(AG_OP_NAME)
#undef AG_OP_NAME
  }
  return "unknown";
}

}  // namespace ag
