#pragma once
// The training losses as the authors' released code has them (docs/DESIGN.md section 6) and the
// generator step that computes them on a batch of samples, each a source clip window, a source
// and a target character.
//
// Legend: B batch, T frames, J = 22 joints, N = B T, E end effectors (5 joints or their sensors).

#include <array>
#include <memory>
#include <vector>

#include "meshret/model.h"
#include "meshret/prepared_character.h"
#include "nn/conv1d.h"

namespace meshret {

// ||Q^_B - Q_A||^2 on the 6-D values, the mean over all of them.
template <typename Real>
Tensor<Real> loss_rec(const Tensor<Real>& q_pred, const Tensor<Real>& q_source);

// The same on the spine joints only (Spine, Spine1, Spine2): the released code holds the torso's
// bend to the source's with a large weight.
template <typename Real>
Tensor<Real> loss_spine(const Tensor<Real>& q_pred, const Tensor<Real>& q_source);

// The DMI loss as the authors' released code computes it (docs/DESIGN.md section 6): per sample (of
// `batch` samples, the N frames being batch x T) and per group, the mean of 1 - cos(d_A, d^_B)
// over the pairs valid on both (target_pairs.valid is M_tgt); the mean over samples, summed over
// the groups. Identical fields give 0, opposite ones 2 per group with valid pairs. A sample or
// group without valid pairs adds 0.
template <typename Real>
Tensor<Real> loss_dmi(const std::array<Tensor<Real>, kGroups>& d_source,
                      const std::array<Tensor<Real>, kGroups>& d_pred, const DmiPairs& target_pairs, int64_t batch);

// The mean squared difference of rotation matrices [.., E, 3, 3] (end effectors' world rotations).
template <typename Real>
Tensor<Real> loss_ee(const Tensor<Real>& ee_pred, const Tensor<Real>& ee_source);

// The joints whose world rotations the released code's "global pose" term compares: the head,
// the upper arms and the shins.
const std::vector<int64_t>& global_pose_joints();

// The sensors of the released code's end-effector velocity term (hands, shins, head) that are
// valid on both characters.
std::vector<int64_t> end_effector_sensors(const std::vector<int>& sensor_bones, const std::vector<uint8_t>& valid_a,
                                          const std::vector<uint8_t>& valid_b);

// Frame-to-frame velocities of the given sensors, relative to the root and over the character's
// height: p [B T, S, 3] posed sensors and root [B T, 3] -> [B, T - 1, E, 3]. The released code
// poses sensors without the root's translation; subtracting it is the same.
template <typename Real>
Tensor<Real> sensor_velocities(const Tensor<Real>& p, const Tensor<Real>& root, const std::vector<int64_t>& sensors,
                               int64_t B, double height);

// The extra model input of the released code (ModelConfig::extra_inputs): the velocities of every
// sensor on the end-effector bones (end_effector_input_sensors) as sensor_velocities gives them,
// the last frame's repeated so that there is one per frame, and 0 where the sensor is invalid:
// p [B T, S, 3], root [B T, 3] -> [B, T, E, 3] (zeros for one-frame windows). Data, no gradient.
template <typename Real>
Tensor<Real> end_effector_velocity_input(const Tensor<Real>& p, const Tensor<Real>& root,
                                         const std::vector<int>& sensor_bones, const std::vector<uint8_t>& valid,
                                         int64_t B, double height);

// The standard GAN loss on discriminator logits (any shape, e.g. [B, T] per frame): the
// generator's mean softplus(-fake), the discriminator's mean softplus(-real) + mean softplus(fake).
template <typename Real>
Tensor<Real> softplus(const Tensor<Real>& x);
template <typename Real>
Tensor<Real> loss_adv_generator(const Tensor<Real>& fake_scores);
template <typename Real>
Tensor<Real> loss_adv_discriminator(const Tensor<Real>& real_scores, const Tensor<Real>& fake_scores);

// The distillation term (not in the released code): toward a teacher's rotations q_teacher
// [B, T, J, 6] (Copy+refine of the same window, train/distill.h), the mean squared difference of
// the 6-D values plus the mean over every sensor of the squared distance between its posed
// positions under the prediction and under the teacher, over R_B^2 (R_B the target's arm
// radius, the unit the contact and penetration terms see): q_pred, q_teacher [B, T, J, 6],
// sensors_pred, sensors_teacher [B T, S, 3].
template <typename Real>
Tensor<Real> loss_distill(const Tensor<Real>& q_pred, const Tensor<Real>& q_teacher, const Tensor<Real>& sensors_pred,
                          const Tensor<Real>& sensors_teacher, double arm_radius);

// The released loss's terms in one order, by the names log.csv's columns carry. The weights'
// values(), the terms' values(), the --weights flag, the first step's gradient log, log.csv and
// the loss plot all list the terms from here.
inline constexpr int kLossTerms = 6;
inline constexpr std::array<const char*, kLossTerms> kLossTermNames = {"rec",         "dmi",   "adv",
                                                                       "ee_velocity", "spine", "global_pose"};
inline constexpr int kAdvTerm = 2;  // the adversarial term: computed apart, from the discriminator

// The released code's weights (meshret_config.yaml), and the distillation weight (0: off).
struct LossWeights {
  double rec = 1, dmi = 5, adv = 1, ee_velocity = 1, spine = 200, global_pose = 5;
  double distill = 0;  // not one of the released terms: outside values(), set by train --distill
  static constexpr int kTerms = kLossTerms;
  // In kLossTermNames' order.
  std::array<double*, kTerms> values() { return {&rec, &dmi, &adv, &ee_velocity, &spine, &global_pose}; }
  std::array<double, kTerms> values() const { return {rec, dmi, adv, ee_velocity, spine, global_pose}; }
};

// B windows of one source clip on one source character, retargeted to one target. A training
// batch is a list of them (the released code's independent samples: one window each).
template <typename Real>
struct Sample {
  const geo::Character* source = nullptr;
  const geo::Character* target = nullptr;
  const Rig<Real>* rig_source = nullptr;
  const Rig<Real>* rig_target = nullptr;
  Tensor<Real> geometry_source, geometry_target;  // [S, 14] (geometry_features)
  Tensor<Real> q_source;                          // [B, T, J, 6]
  Tensor<Real> root_source;                       // [B, T, 3] absolute root positions
  Tensor<Real> q_teacher;                         // [B, T, J, 6] distillation target, or undefined
};

// The characters' part of a sample between two prepared characters; the caller fills the motion.
Sample<float> sample_of(const PreparedCharacter& source, const PreparedCharacter& target);

template <typename Real>
struct LossTerms {
  Tensor<Real> total;                                           // weighted sum
  Tensor<Real> rec, dmi, adv, ee_velocity, spine, global_pose;  // unweighted terms
  // The unweighted terms in kLossTermNames' order.
  std::array<Tensor<Real>*, kLossTerms> values() { return {&rec, &dmi, &adv, &ee_velocity, &spine, &global_pose}; }
  std::array<const Tensor<Real>*, kLossTerms> values() const {
    return {&rec, &dmi, &adv, &ee_velocity, &spine, &global_pose};
  }
  Tensor<Real> distill;  // unweighted; over the windows with a teacher (0 when none has one)
  Tensor<Real> q_pred;   // [B, T, J, 6], the batch's samples in order
  int64_t dmi_pairs = 0;
};

// The source side of a sample, computed once (data, no gradient): the posed source skeleton and
// sensors, its DMI pairs selected and read, and the model input built from them.
template <typename Real>
struct PreparedSample {
  Tensor<Real> transforms_a;                   // [N, J, 4, 4]
  Tensor<Real> sensors_a;                      // [N, S, 3] posed source sensors
  std::array<Tensor<Real>, kGroups> d_source;  // pair vectors of the source
  DmiPairs pairs;                           // M_src
  ModelInput<Real> in;                      // points at `pairs`: do not copy, use in place
};
template <typename Real>
void prepare_sample(const Sample<Real>& s, const DmiLayout& layout, PreparedSample<Real>& out);

// A batch of samples prepared, and one model input for all of them (their windows concatenated).
template <typename Real>
struct PreparedBatch {
  std::vector<std::unique_ptr<PreparedSample<Real>>> samples;
  DmiPairs pairs;     // every sample's pairs, in order
  ModelInput<Real> in;  // points at `pairs`
};
template <typename Real>
void prepare_batch(const std::vector<Sample<Real>>& batch, const DmiLayout& layout, PreparedBatch<Real>& out);

// The model's prediction Q^_B [B, T, J, 6] for the sample (no loss).
template <typename Real>
Tensor<Real> predict(MeshRetModel<Real>& model, const Sample<Real>& s);

// The counts the terms are averaged over when the batch is one share of a larger one
// (data-parallel training, train/distributed.h): every term is then this share's part of the
// global mean, so that the sums over the shares are the global terms and their gradients. 0:
// this batch's own counts.
struct BatchTotals {
  int64_t windows = 0;  // windows of the whole batch
  int64_t taught = 0;   // ... of them with a distillation teacher
};

// The weighted losses of a prediction q_pred [B, T, J, 6] of the batch (the samples' windows in
// order), differentiable in q_pred: each term the mean over the batch's windows. Each target's
// root follows its source's scaled by the ratio of the hip heights. With a discriminator, the
// adversarial term is included (its weight otherwise ignored).
template <typename Real>
LossTerms<Real> prediction_loss(const Tensor<Real>& q_pred, const PreparedBatch<Real>& prepared,
                                const std::vector<Sample<Real>>& batch, nn::TemporalDiscriminator<Real>* discriminator,
                                const LossWeights& weights = {}, const BatchTotals& totals = {});

// How hard each weighted term pulls on the network's output: the norm of the gradient of
// w_k x term_k with respect to the prediction q_pred, in LossWeights::values() order (adv 0
// without a discriminator). The discriminator's parameter gradients are left dirty (zero them).
template <typename Real>
std::array<double, LossWeights::kTerms> output_gradient_norms(const Tensor<Real>& q_pred,
                                                              const PreparedBatch<Real>& prepared,
                                                              const std::vector<Sample<Real>>& batch,
                                                              nn::TemporalDiscriminator<Real>* discriminator,
                                                              const LossWeights& weights);

// The same for the distillation term, weight x loss_distill (0 when no sample has a teacher).
template <typename Real>
double distill_gradient_norm(const Tensor<Real>& q_pred, const PreparedBatch<Real>& prepared,
                             const std::vector<Sample<Real>>& batch, double weight);

// Runs the model on the batch and computes its prediction_loss.
template <typename Real>
LossTerms<Real> generator_loss(MeshRetModel<Real>& model, nn::TemporalDiscriminator<Real>* discriminator,
                               const std::vector<Sample<Real>>& batch, const LossWeights& weights = {});

}  // namespace meshret
