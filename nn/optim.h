#pragma once
// Optimisation: Adam and AdamW with PyTorch's update rule, gradient-norm clipping and
// learning-rate schedules.

#include <string>
#include <vector>

#include "nn/module.h"

namespace nn {

class Checkpoint;

struct AdamOptions {
  double lr = 1e-4;
  double beta1 = 0.9, beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0;
  bool decoupled_weight_decay = false;  // false: Adam (L2 added to the gradient); true: AdamW
  static AdamOptions adamw(double lr, double weight_decay = 1e-2) {
    AdamOptions o;
    o.lr = lr, o.weight_decay = weight_decay, o.decoupled_weight_decay = true;
    return o;
  }
};

// torch.optim.Adam / AdamW (PyTorch 1.13's single-tensor rule, amsgrad off), step by step:
//   (AdamW) p *= 1 - lr wd;  (Adam) g += wd p
//   m = b1 m + (1 - b1) g;   v = b2 v + (1 - b2) g^2
//   p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)
// with t counted per parameter; parameters without a gradient are skipped, as PyTorch does.
template <typename T>
class Adam {
 public:
  Adam(std::vector<std::pair<std::string, Tensor<T>*>> params, const AdamOptions& options);
  void step();
  void zero_grad();
  double lr() const { return options_.lr; }
  void set_lr(double lr) { options_.lr = lr; }
  const AdamOptions& options() const { return options_; }

  // Moments and step counts as checkpoint tensors "<prefix>m.<name>", "<prefix>v.<name>",
  // "<prefix>step.<name>"; loading checks every shape before changing anything.
  void save_state(Checkpoint& ckpt, const std::string& prefix = "adam.") const;
  void load_state(const Checkpoint& ckpt, const std::string& prefix = "adam.");

 private:
  struct Slot {
    std::string name;
    Tensor<T>* param;
    std::vector<T> m, v;
    int64_t steps = 0;
  };
  std::vector<Slot> slots_;
  AdamOptions options_;
};

// Scales all gradients by max_norm / (total + 1e-6) when their joint L2 norm exceeds max_norm
// (torch.nn.utils.clip_grad_norm_); returns the norm before clipping.
template <typename T>
double clip_grad_norm(const std::vector<std::pair<std::string, Tensor<T>*>>& params, double max_norm);

// Learning rate by step: constant; linear warm-up from 0 over warmup_steps then constant; or
// warm-up then cosine decay to min_lr at total_steps.
struct LrSchedule {
  enum class Kind { constant, warmup, cosine } kind = Kind::constant;
  double base_lr = 1e-4;
  int64_t warmup_steps = 0;
  int64_t total_steps = 0;  // cosine only
  double min_lr = 0;        // cosine only
  double lr_at(int64_t step) const;
};

}  // namespace nn
