#pragma once
// The four training losses (DESIGN.md section 1, item 5) and the generator step that computes
// them from a source clip window, a source and a target character.
//
// Legend: B batch, T frames, J = 22 joints, N = B T, E = 5 end effectors.

#include <array>

#include "meshret/model.h"
#include "nn/conv1d.h"

namespace meshret {

// ||Q^_B - Q_A||^2 on the 6-D values, the mean over all of them.
template <typename T>
Tensor<T> loss_rec(const Tensor<T>& q_pred, const Tensor<T>& q_source);

// The DMI loss as the authors' released code computes it (DESIGN.md section 6): per sample (of
// `batch` samples, the N frames being batch x T) and per group, the mean of 1 - cos(d_A, d^_B)
// over the pairs valid on both (target_pairs.valid is M_tgt); the mean over samples, summed over
// the groups. Identical fields give 0, opposite ones 2 per group with valid pairs. A sample or
// group without valid pairs adds 0.
template <typename T>
Tensor<T> loss_dmi(const std::array<Tensor<T>, kGroups>& d_source, const std::array<Tensor<T>, kGroups>& d_pred,
                   const DmiPairs& target_pairs, int64_t batch);

// The mean squared difference of the end effectors' world rotation matrices [.., E, 3, 3].
template <typename T>
Tensor<T> loss_ee(const Tensor<T>& ee_pred, const Tensor<T>& ee_source);

// The standard GAN loss on discriminator logits: the generator's mean softplus(-fake), the
// discriminator's mean softplus(-real) + mean softplus(fake).
template <typename T>
Tensor<T> softplus(const Tensor<T>& x);
template <typename T>
Tensor<T> loss_adv_generator(const Tensor<T>& fake_scores);
template <typename T>
Tensor<T> loss_adv_discriminator(const Tensor<T>& real_scores, const Tensor<T>& fake_scores);

struct LossWeights {
  double rec = 1, dmi = 5, adv = 1, ee = 1;  // the paper's
};

// A batch of B windows of one source clip on one source character, retargeted to one target.
template <typename T>
struct Sample {
  const geo::Character* source = nullptr;
  const geo::Character* target = nullptr;
  const Rig<T>* rig_source = nullptr;
  const Rig<T>* rig_target = nullptr;
  Tensor<T> geometry_source, geometry_target;  // [S, 14] (geometry_features)
  Tensor<T> q_source;                          // [B, T, J, 6]
  Tensor<T> root_source;                       // [B, T, 3] absolute root positions
};

template <typename T>
struct LossTerms {
  Tensor<T> total, rec, dmi, adv, ee;  // unweighted terms
  Tensor<T> q_pred;                    // [B, T, J, 6]
  int64_t dmi_pairs = 0;
};

// The source side of a sample, computed once (data, no gradient): the posed source skeleton,
// its DMI pairs selected and read, and the model input built from them.
template <typename T>
struct PreparedSample {
  Tensor<T> transforms_a;                   // [N, J, 4, 4]
  std::array<Tensor<T>, kGroups> d_source;  // unscaled pair vectors of the source
  DmiPairs pairs;                           // M_src
  ModelInput<T> in;                         // points at `pairs`: do not copy, use in place
};
template <typename T>
void prepare_sample(const Sample<T>& s, const DmiLayout& layout, double dmi_scale, PreparedSample<T>& out);

// The model's prediction Q^_B [B, T, J, 6] for the sample (no loss).
template <typename T>
Tensor<T> predict(MeshRetModel<T>& model, const Sample<T>& s);

// The weighted losses of a prediction q_pred [B, T, J, 6] of the prepared sample, differentiable
// in q_pred. The target's root follows the source's scaled by the ratio of the hip heights.
// With a discriminator, the adversarial term is included (its weight otherwise ignored).
template <typename T>
LossTerms<T> prediction_loss(const Tensor<T>& q_pred, const PreparedSample<T>& prepared, const Sample<T>& s,
                             nn::TemporalDiscriminator<T>* discriminator, const LossWeights& weights = {});

// How hard each weighted term pulls on the network's output: the norm of the gradient of
// w_k x term_k with respect to the prediction q_pred [B, T, J, 6], for rec, dmi, adv (0 without a
// discriminator) and ee. The discriminator's parameter gradients are left dirty (zero them).
struct OutputGradientNorms {
  double rec = 0, dmi = 0, adv = 0, ee = 0;
};
template <typename T>
OutputGradientNorms output_gradient_norms(const Tensor<T>& q_pred, const PreparedSample<T>& prepared, const Sample<T>& s,
                                          nn::TemporalDiscriminator<T>* discriminator, const LossWeights& weights);

// Runs the model on the sample and computes its prediction_loss.
template <typename T>
LossTerms<T> generator_loss(MeshRetModel<T>& model, nn::TemporalDiscriminator<T>* discriminator, const Sample<T>& s,
                            const LossWeights& weights = {});

}  // namespace meshret
