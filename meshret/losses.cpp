#include "meshret/losses.h"

#include <algorithm>
#include <cmath>

namespace meshret {

template <typename T>
Tensor<T> loss_rec(const Tensor<T>& q_pred, const Tensor<T>& q_source) {
  const Tensor<T> diff = ag::sub(q_pred, q_source);
  return ag::mean(ag::mul(diff, diff));
}

template <typename T>
Tensor<T> loss_dmi(const std::array<Tensor<T>, kGroups>& d_source, const std::array<Tensor<T>, kGroups>& d_pred,
                   const DmiPairs& target_pairs, int64_t batch) {
  Tensor<T> total = Tensor<T>::scalar(0);
  for (int g = 0; g < kGroups; ++g) {
    const GroupPairs& pairs = target_pairs.groups[g];
    const int64_t n = int64_t(pairs.valid.size());
    AG_CHECK(d_source[g].shape() == d_pred[g].shape() && d_pred[g].numel() == n * 3, "loss_dmi: group ", g,
             " shapes ", d_source[g].shape(), " and ", d_pred[g].shape(), " for ", n, " pairs");
    AG_CHECK(batch > 0 && n % batch == 0, "loss_dmi: ", n, " pairs of group ", g, " do not split into ", batch,
             " samples");
    // Each valid pair weighs 1 / (its sample's valid pairs x batch): the per-sample mean, then the batch mean.
    const int64_t per_sample = n / batch;
    std::vector<T> weight(n, T(0));
    for (int64_t b = 0; b < batch; ++b) {
      const auto first = pairs.valid.begin() + b * per_sample;
      const int64_t count = std::count(first, first + per_sample, uint8_t(1));
      for (int64_t q = b * per_sample; q < (b + 1) * per_sample; ++q)
        if (pairs.valid[q]) weight[q] = T(1) / T(count * batch);
    }
    const Tensor<T> cos = ag::cosine_similarity(d_source[g], d_pred[g], -1);  // [N, K, P]
    total = ag::add(total, ag::sum(ag::mul(ag::add_scalar(ag::neg(cos), T(1)), Tensor<T>::from_values(cos.shape(), weight))));
  }
  return total;
}

template <typename T>
Tensor<T> loss_ee(const Tensor<T>& ee_pred, const Tensor<T>& ee_source) {
  const Tensor<T> diff = ag::sub(ee_pred, ee_source);
  return ag::mean(ag::mul(diff, diff));
}

template <typename T>
Tensor<T> softplus(const Tensor<T>& x) {
  // log(1 + e^x) = max(x, 0) + log(1 + e^-|x|), stable for large |x|.
  return ag::add(ag::relu(x), ag::log(ag::add_scalar(ag::exp(ag::neg(ag::abs(x))), T(1))));
}

template <typename T>
Tensor<T> loss_adv_generator(const Tensor<T>& fake_scores) {
  return ag::mean(softplus(ag::neg(fake_scores)));
}

template <typename T>
Tensor<T> loss_adv_discriminator(const Tensor<T>& real_scores, const Tensor<T>& fake_scores) {
  return ag::add(ag::mean(softplus(ag::neg(real_scores))), ag::mean(softplus(fake_scores)));
}

namespace {

// [B, S, 14] and the [B, S] mask from one character's [S, 14] features.
template <typename T>
Tensor<T> repeat_batch(const Tensor<T>& features, int64_t B) {
  std::vector<Tensor<T>> copies(B, features);
  return ag::stack(copies, 0);
}
ag::Mask repeat_mask(const std::vector<uint8_t>& valid, int64_t B) {
  std::vector<uint8_t> m;
  for (int64_t b = 0; b < B; ++b) m.insert(m.end(), valid.begin(), valid.end());
  return ag::Mask(ag::Shape{B, int64_t(valid.size())}, m);
}

}  // namespace

template <typename T>
void prepare_sample(const Sample<T>& s, const DmiLayout& layout, double dmi_scale, PreparedSample<T>& p) {
  const int64_t B = s.q_source.dim(0), frames = s.q_source.dim(1), N = B * frames;
  std::array<Tensor<T>, kGroups> d_input;
  {
    ag::NoGradGuard no_grad;
    p.transforms_a = pose_skeleton(*s.rig_source, rot6d_to_matrix(ag::reshape(s.q_source, {N, 22, 6})),
                                   ag::reshape(s.root_source, {N, 3}));
    const PosedSensors<T> posed_a = pose_sensors(*s.rig_source, p.transforms_a);
    p.pairs = select_pairs(posed_a.p, s.rig_source->valid, layout);
    const T scale = T(dmi_scale / s.source->height);
    for (int g = 0; g < kGroups; ++g) {
      p.d_source[g] = pair_vectors(posed_a, p.pairs.groups[g]);
      d_input[g] = ag::mul_scalar(p.d_source[g], scale);
    }
  }
  p.in.q_source = s.q_source;
  p.in.d_source = d_input;
  p.in.pairs = &p.pairs;
  p.in.geometry_source = repeat_batch(s.geometry_source, B);
  p.in.geometry_target = repeat_batch(s.geometry_target, B);
  p.in.valid_source = repeat_mask(s.rig_source->valid, B);
  p.in.valid_target = repeat_mask(s.rig_target->valid, B);
}

template <typename T>
Tensor<T> predict(MeshRetModel<T>& model, const Sample<T>& s) {
  PreparedSample<T> p;
  prepare_sample(s, model.layout(), model.config().dmi_scale, p);
  return model.forward(p.in);
}

template <typename T>
LossTerms<T> prediction_loss(const Tensor<T>& q_pred, const PreparedSample<T>& p, const Sample<T>& s,
                             nn::TemporalDiscriminator<T>* discriminator, const LossWeights& w) {
  const int64_t B = s.q_source.dim(0), frames = s.q_source.dim(1), N = B * frames;
  LossTerms<T> out;
  out.q_pred = q_pred;
  const Tensor<T> root_b =
      ag::mul_scalar(ag::reshape(s.root_source, {N, 3}), T(s.target->hip_height / s.source->hip_height));
  const Tensor<T> transforms_b = pose_skeleton(*s.rig_target, rot6d_to_matrix(ag::reshape(q_pred, {N, 22, 6})), root_b);
  const PosedSensors<T> posed_b = pose_sensors(*s.rig_target, transforms_b);
  const DmiPairs target_pairs = restrict_to_target(p.pairs, s.rig_target->valid);
  std::array<Tensor<T>, kGroups> d_pred;
  for (int g = 0; g < kGroups; ++g) d_pred[g] = pair_vectors(posed_b, target_pairs.groups[g]);
  out.dmi_pairs = target_pairs.valid_count();

  out.rec = loss_rec(q_pred, s.q_source);
  out.dmi = loss_dmi(p.d_source, d_pred, target_pairs, B);
  out.ee = loss_ee(end_effector_rotations(transforms_b), end_effector_rotations(p.transforms_a));
  out.total = ag::add(ag::add(ag::mul_scalar(out.rec, T(w.rec)), ag::mul_scalar(out.dmi, T(w.dmi))),
                      ag::mul_scalar(out.ee, T(w.ee)));
  if (discriminator) {
    out.adv = loss_adv_generator(discriminator->forward(ag::reshape(q_pred, {B, frames, 22 * 6})));
    out.total = ag::add(out.total, ag::mul_scalar(out.adv, T(w.adv)));
  } else {
    out.adv = Tensor<T>::scalar(0);
  }
  return out;
}

template <typename T>
OutputGradientNorms output_gradient_norms(const Tensor<T>& q_pred, const PreparedSample<T>& p, const Sample<T>& s,
                                          nn::TemporalDiscriminator<T>* discriminator, const LossWeights& w) {
  OutputGradientNorms out;
  double* norms[4] = {&out.rec, &out.dmi, &out.adv, &out.ee};
  for (int k = 0; k < 4; ++k) {
    if (k == 2 && !discriminator) continue;
    LossWeights only{0, 0, 0, 0};
    double* weight[4] = {&only.rec, &only.dmi, &only.adv, &only.ee};
    const double* given[4] = {&w.rec, &w.dmi, &w.adv, &w.ee};
    *weight[k] = *given[k];
    Tensor<T> q = q_pred.detach();
    q.set_requires_grad(true);
    prediction_loss(q, p, s, k == 2 ? discriminator : nullptr, only).total.backward();
    double sum = 0;
    for (const T v : q.grad().to_vector()) sum += double(v) * double(v);
    *norms[k] = std::sqrt(sum);
  }
  return out;
}

template <typename T>
LossTerms<T> generator_loss(MeshRetModel<T>& model, nn::TemporalDiscriminator<T>* discriminator, const Sample<T>& s,
                            const LossWeights& w) {
  PreparedSample<T> p;
  prepare_sample(s, model.layout(), model.config().dmi_scale, p);
  return prediction_loss(model.forward(p.in), p, s, discriminator, w);
}

#define MESHRET_INSTANTIATE(T)                                                                              \
  template Tensor<T> loss_rec(const Tensor<T>&, const Tensor<T>&);                                          \
  template Tensor<T> loss_dmi(const std::array<Tensor<T>, kGroups>&, const std::array<Tensor<T>, kGroups>&, \
                              const DmiPairs&, int64_t);                                                    \
  template Tensor<T> loss_ee(const Tensor<T>&, const Tensor<T>&);                                           \
  template Tensor<T> softplus(const Tensor<T>&);                                                            \
  template Tensor<T> loss_adv_generator(const Tensor<T>&);                                                  \
  template Tensor<T> loss_adv_discriminator(const Tensor<T>&, const Tensor<T>&);                            \
  template void prepare_sample(const Sample<T>&, const DmiLayout&, double, PreparedSample<T>&);             \
  template Tensor<T> predict(MeshRetModel<T>&, const Sample<T>&);                                           \
  template LossTerms<T> prediction_loss(const Tensor<T>&, const PreparedSample<T>&, const Sample<T>&,       \
                                        nn::TemporalDiscriminator<T>*, const LossWeights&);                 \
  template LossTerms<T> generator_loss(MeshRetModel<T>&, nn::TemporalDiscriminator<T>*, const Sample<T>&,   \
                                       const LossWeights&);                                                 \
  template OutputGradientNorms output_gradient_norms(const Tensor<T>&, const PreparedSample<T>&,            \
                                                     const Sample<T>&, nn::TemporalDiscriminator<T>*,       \
                                                     const LossWeights&);
MESHRET_INSTANTIATE(float)
MESHRET_INSTANTIATE(double)

}  // namespace meshret
