#include "nn/optim.h"

#include <cmath>

#include "nn/checkpoint.h"

namespace nn {

template <typename T>
Adam<T>::Adam(std::vector<std::pair<std::string, Tensor<T>*>> params, const AdamOptions& options) : options_(options) {
  for (auto& [name, p] : params)
    slots_.push_back({name, p, std::vector<T>(p->numel(), T(0)), std::vector<T>(p->numel(), T(0))});
}

template <typename T>
void Adam<T>::step() {
  ag::NoGradGuard no_grad;
  const AdamOptions& o = options_;
  for (Slot& s : slots_) {
    if (!s.param->has_grad()) continue;
    ++s.steps;
    T* p = s.param->data();
    const T* grad = s.param->grad_data();
    const double bias1 = 1 - std::pow(o.beta1, double(s.steps)), bias2 = 1 - std::pow(o.beta2, double(s.steps));
    const T step_size = T(o.lr / bias1), bias2_sqrt = T(std::sqrt(bias2));
    const T b1 = T(o.beta1), b2 = T(o.beta2), eps = T(o.eps), wd = T(o.weight_decay);
    const T decay = T(1 - o.lr * o.weight_decay);
    const int64_t n = s.param->numel();
    for (int64_t i = 0; i < n; ++i) {
      T g = grad[i];
      if (o.weight_decay != 0) {
        if (o.decoupled_weight_decay)
          p[i] *= decay;
        else
          g += wd * p[i];
      }
      s.m[i] = s.m[i] * b1 + g * (T(1) - b1);
      s.v[i] = s.v[i] * b2 + g * g * (T(1) - b2);
      const T denom = std::sqrt(s.v[i]) / bias2_sqrt + eps;
      p[i] += -step_size * (s.m[i] / denom);
    }
  }
}

template <typename T>
void Adam<T>::zero_grad() {
  for (Slot& s : slots_) s.param->zero_grad();
}

template <typename T>
void Adam<T>::save_state(Checkpoint& ckpt, const std::string& prefix) const {
  for (const Slot& s : slots_) {
    ckpt.put(prefix + "m." + s.name, Tensor<T>::from_values(s.param->shape(), s.m));
    ckpt.put(prefix + "v." + s.name, Tensor<T>::from_values(s.param->shape(), s.v));
    ckpt.put_int64(prefix + "step." + s.name, {s.steps});
  }
}

template <typename T>
void Adam<T>::load_state(const Checkpoint& ckpt, const std::string& prefix) {
  // Read and check everything first, so that a mismatch changes nothing.
  std::vector<Tensor<T>> ms, vs;
  std::vector<int64_t> steps;
  for (const Slot& s : slots_) {
    ms.push_back(ckpt.tensor<T>(prefix + "m." + s.name, s.param->shape()));
    vs.push_back(ckpt.tensor<T>(prefix + "v." + s.name, s.param->shape()));
    std::vector<int64_t> st = ckpt.int64_values(prefix + "step." + s.name);
    AG_CHECK(st.size() == 1, "checkpoint ", ckpt.source, ": '", prefix, "step.", s.name, "' should hold one value");
    steps.push_back(st[0]);
  }
  for (size_t k = 0; k < slots_.size(); ++k) {
    slots_[k].m = ms[k].to_vector();
    slots_[k].v = vs[k].to_vector();
    slots_[k].steps = steps[k];
  }
}

template <typename T>
double clip_grad_norm(const std::vector<std::pair<std::string, Tensor<T>*>>& params, double max_norm) {
  double total = 0;
  for (auto& [name, p] : params)
    if (p->has_grad()) {
      const T* g = p->grad_data();
      const int64_t n = p->numel();
      for (int64_t i = 0; i < n; ++i) total += double(g[i]) * double(g[i]);
    }
  total = std::sqrt(total);
  const double scale = max_norm / (total + 1e-6);
  if (scale < 1)
    for (auto& [name, p] : params)
      if (p->has_grad()) {
        T* g = p->grad_data();
        const int64_t n = p->numel();
        for (int64_t i = 0; i < n; ++i) g[i] *= T(scale);
      }
  return total;
}

double LrSchedule::lr_at(int64_t step) const {
  if (kind == Kind::constant) return base_lr;
  if (step < warmup_steps) return base_lr * double(step + 1) / double(warmup_steps);
  if (kind == Kind::warmup) return base_lr;
  const double span = double(std::max<int64_t>(total_steps - warmup_steps, 1));
  const double progress = std::min(1.0, double(step - warmup_steps) / span);
  return min_lr + 0.5 * (base_lr - min_lr) * (1 + std::cos(M_PI * progress));
}

template class Adam<float>;
template class Adam<double>;
template double clip_grad_norm(const std::vector<std::pair<std::string, Tensor<float>*>>&, double);
template double clip_grad_norm(const std::vector<std::pair<std::string, Tensor<double>*>>&, double);

}  // namespace nn
