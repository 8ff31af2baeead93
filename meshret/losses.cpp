#include "meshret/losses.h"

#include <algorithm>
#include <cmath>

namespace meshret {

Sample<float> sample_of(const PreparedCharacter& source, const PreparedCharacter& target) {
  Sample<float> s;
  s.source = &source.character, s.target = &target.character, s.rig_source = &source.rig, s.rig_target = &target.rig;
  s.geometry_source = source.geometry, s.geometry_target = target.geometry;
  return s;
}

template <typename Real>
Tensor<Real> loss_rec(const Tensor<Real>& q_pred, const Tensor<Real>& q_source) {
  const Tensor<Real> diff = ag::sub(q_pred, q_source);
  return ag::mean(ag::mul(diff, diff));
}

template <typename Real>
Tensor<Real> loss_spine(const Tensor<Real>& q_pred, const Tensor<Real>& q_source) {
  const ag::Index spine(std::vector<int64_t>{geo::Spine, geo::Spine1, geo::Spine2});
  return loss_rec(ag::index_select(q_pred, 2, spine), ag::index_select(q_source, 2, spine));
}

template <typename Real>
Tensor<Real> loss_dmi(const std::array<Tensor<Real>, kGroups>& d_source,
                      const std::array<Tensor<Real>, kGroups>& d_pred, const DmiPairs& target_pairs, int64_t batch) {
  Tensor<Real> total = Tensor<Real>::scalar(0);
  for (int g = 0; g < kGroups; ++g) {
    const GroupPairs& pairs = target_pairs.groups[g];
    const int64_t n = int64_t(pairs.valid.size());
    AG_CHECK(d_source[g].shape() == d_pred[g].shape() && d_pred[g].numel() == n * 3, "loss_dmi: group ", g,
             " shapes ", d_source[g].shape(), " and ", d_pred[g].shape(), " for ", n, " pairs");
    AG_CHECK(batch > 0 && n % batch == 0, "loss_dmi: ", n, " pairs of group ", g, " do not split into ", batch,
             " samples");
    // Each valid pair weighs 1 / (its sample's valid pairs x batch): the per-sample mean, then the batch mean.
    const int64_t per_sample = n / batch;
    std::vector<Real> weight(n, Real(0));
    for (int64_t b = 0; b < batch; ++b) {
      const auto first = pairs.valid.begin() + b * per_sample;
      const int64_t count = std::count(first, first + per_sample, uint8_t(1));
      for (int64_t q = b * per_sample; q < (b + 1) * per_sample; ++q)
        if (pairs.valid[q]) weight[q] = Real(1) / Real(count * batch);
    }
    const Tensor<Real> cos = ag::cosine_similarity(d_source[g], d_pred[g], -1);  // [N, K, P]
    total = ag::add(
        total, ag::sum(ag::mul(ag::add_scalar(ag::neg(cos), Real(1)), Tensor<Real>::from_values(cos.shape(), weight))));
  }
  return total;
}

template <typename Real>
Tensor<Real> loss_ee(const Tensor<Real>& ee_pred, const Tensor<Real>& ee_source) {
  const Tensor<Real> diff = ag::sub(ee_pred, ee_source);
  return ag::mean(ag::mul(diff, diff));
}

const std::vector<int64_t>& global_pose_joints() {
  static const std::vector<int64_t> joints{geo::Head, geo::LeftArm, geo::RightArm, geo::LeftLeg, geo::RightLeg};
  return joints;
}

std::vector<int64_t> end_effector_sensors(const std::vector<int>& bones, const std::vector<uint8_t>& valid_a,
                                          const std::vector<uint8_t>& valid_b) {
  AG_CHECK(valid_a.size() == bones.size() && valid_b.size() == bones.size(), "end_effector_sensors: ", bones.size(),
           " sensors, masks of ", valid_a.size(), " and ", valid_b.size());
  std::vector<int64_t> out;
  for (const int64_t s : end_effector_input_sensors(bones))
    if (valid_a[size_t(s)] && valid_b[size_t(s)]) out.push_back(s);
  return out;
}

template <typename Real>
Tensor<Real> sensor_velocities(const Tensor<Real>& p, const Tensor<Real>& root, const std::vector<int64_t>& sensors,
                               int64_t B, double height) {
  AG_CHECK(p.rank() == 3 && p.dim(2) == 3 && root.shape() == ag::Shape({p.dim(0), 3}) && B > 0 && p.dim(0) % B == 0,
           "sensor_velocities: sensors of shape ", p.shape(), " and root of shape ", root.shape(), " for ", B,
           " windows");
  const int64_t N = p.dim(0), frames = N / B, E = int64_t(sensors.size());
  const Tensor<Real> local = ag::sub(ag::index_select(p, 1, ag::Index(sensors)), ag::reshape(root, {N, 1, 3}));
  const Tensor<Real> x = ag::mul_scalar(ag::reshape(local, {B, frames, E, 3}), Real(1 / height));
  return ag::sub(ag::slice(x, 1, 1, frames), ag::slice(x, 1, 0, frames - 1));
}

template <typename Real>
Tensor<Real> softplus(const Tensor<Real>& x) {
  // log(1 + e^x) = max(x, 0) + log(1 + e^-|x|), stable for large |x|.
  return ag::add(ag::relu(x), ag::log(ag::add_scalar(ag::exp(ag::neg(ag::abs(x))), Real(1))));
}

template <typename Real>
Tensor<Real> loss_adv_generator(const Tensor<Real>& fake_scores) {
  return ag::mean(softplus(ag::neg(fake_scores)));
}

template <typename Real>
Tensor<Real> loss_adv_discriminator(const Tensor<Real>& real_scores, const Tensor<Real>& fake_scores) {
  return ag::add(ag::mean(softplus(ag::neg(real_scores))), ag::mean(softplus(fake_scores)));
}

namespace {

// [B, S, 14] and the [B, S] mask from one character's [S, 14] features.
template <typename Real>
Tensor<Real> repeat_batch(const Tensor<Real>& features, int64_t B) {
  std::vector<Tensor<Real>> copies(B, features);
  return ag::stack(copies, 0);
}
ag::Mask repeat_mask(const std::vector<uint8_t>& valid, int64_t B) {
  std::vector<uint8_t> m;
  for (int64_t b = 0; b < B; ++b) m.insert(m.end(), valid.begin(), valid.end());
  return ag::Mask(ag::Shape{B, int64_t(valid.size())}, m);
}

}  // namespace

template <typename Real>
void prepare_sample(const Sample<Real>& s, const DmiLayout& layout, PreparedSample<Real>& p) {
  const int64_t B = s.q_source.dim(0), frames = s.q_source.dim(1), N = B * frames;
  std::array<Tensor<Real>, kGroups> features;
  {
    ag::NoGradGuard no_grad;
    p.transforms_a = pose_skeleton(*s.rig_source, rot6d_to_matrix(ag::reshape(s.q_source, {N, kJoints, 6})),
                                   ag::reshape(s.root_source, {N, 3}));
    const PosedSensors<Real> posed_a = pose_sensors(*s.rig_source, p.transforms_a);
    p.sensors_a = posed_a.p;
    p.pairs = select_pairs(posed_a.p, s.rig_source->valid, layout);
    for (int g = 0; g < kGroups; ++g) {
      p.d_source[g] = pair_vectors(posed_a, p.pairs.groups[g]);
      features[g] = pair_features(p.d_source[g], s.source->height);
    }
    p.in.ee_velocity_source = end_effector_velocity_input(p.sensors_a, ag::reshape(s.root_source, {N, 3}),
                                                          s.rig_source->sensor_bones, s.rig_source->valid, B,
                                                          s.source->height);
  }
  p.in.q_source = s.q_source;
  p.in.d_source = features;
  p.in.pairs = &p.pairs;
  p.in.geometry_source = repeat_batch(s.geometry_source, B);
  p.in.geometry_target = repeat_batch(s.geometry_target, B);
  p.in.valid_source = repeat_mask(s.rig_source->valid, B);
  p.in.valid_target = repeat_mask(s.rig_target->valid, B);
}

namespace {

GroupPairs concat_pairs(const std::vector<const GroupPairs*>& parts) {
  GroupPairs out = *parts[0];
  for (size_t k = 1; k < parts.size(); ++k) {
    const GroupPairs& g = *parts[k];
    AG_CHECK(g.K == out.K && g.P == out.P, "concat_pairs: ", g.K, " x ", g.P, " pairs after ", out.K, " x ", out.P);
    out.N += g.N;
    out.i.insert(out.i.end(), g.i.begin(), g.i.end());
    out.j.insert(out.j.end(), g.j.begin(), g.j.end());
    out.valid.insert(out.valid.end(), g.valid.begin(), g.valid.end());
  }
  return out;
}

ag::Mask concat_masks(const std::vector<const ag::Mask*>& parts) {
  std::vector<uint8_t> values;
  int64_t rows = 0;
  for (const ag::Mask* m : parts) values.insert(values.end(), m->values.begin(), m->values.end()), rows += m->shape[0];
  return ag::Mask(ag::Shape{rows, parts[0]->shape[1]}, values);
}

}  // namespace

template <typename Real>
void prepare_batch(const std::vector<Sample<Real>>& batch, const DmiLayout& layout, PreparedBatch<Real>& out) {
  AG_CHECK(!batch.empty(), "prepare_batch: no samples");
  out.samples.clear();
  std::vector<Tensor<Real>> q, geometry_source, geometry_target, ee_velocity;
  std::array<std::vector<Tensor<Real>>, kGroups> features;
  std::array<std::vector<const GroupPairs*>, kGroups> pairs;
  std::vector<const ag::Mask*> valid_source, valid_target;
  for (const Sample<Real>& s : batch) {
    out.samples.push_back(std::make_unique<PreparedSample<Real>>());
    PreparedSample<Real>& p = *out.samples.back();
    prepare_sample(s, layout, p);
    q.push_back(p.in.q_source);
    geometry_source.push_back(p.in.geometry_source);
    geometry_target.push_back(p.in.geometry_target);
    ee_velocity.push_back(p.in.ee_velocity_source);
    valid_source.push_back(&p.in.valid_source);
    valid_target.push_back(&p.in.valid_target);
    for (int g = 0; g < kGroups; ++g) features[g].push_back(p.in.d_source[g]), pairs[g].push_back(&p.pairs.groups[g]);
  }
  for (int g = 0; g < kGroups; ++g) {
    out.pairs.groups[g] = concat_pairs(pairs[g]);
    out.in.d_source[g] = ag::concat(features[g], 0);
  }
  out.in.q_source = ag::concat(q, 0);
  out.in.pairs = &out.pairs;
  out.in.geometry_source = ag::concat(geometry_source, 0);
  out.in.geometry_target = ag::concat(geometry_target, 0);
  out.in.valid_source = concat_masks(valid_source);
  out.in.valid_target = concat_masks(valid_target);
  out.in.ee_velocity_source = ag::concat(ee_velocity, 0);
}

template <typename Real>
Tensor<Real> predict(MeshRetModel<Real>& model, const Sample<Real>& s) {
  PreparedSample<Real> p;
  prepare_sample(s, model.layout(), p);
  return model.forward(p.in);
}

template <typename Real>
Tensor<Real> end_effector_velocity_input(const Tensor<Real>& p, const Tensor<Real>& root,
                                         const std::vector<int>& sensor_bones, const std::vector<uint8_t>& valid,
                                         int64_t B, double height) {
  const std::vector<int64_t> sensors = end_effector_input_sensors(sensor_bones);
  const int64_t frames = p.dim(0) / std::max<int64_t>(B, 1), E = int64_t(sensors.size());
  if (frames < 2) return Tensor<Real>::zeros({B, frames, E, 3});
  const Tensor<Real> v = sensor_velocities(p, root, sensors, B, height);  // [B, T - 1, E, 3]
  std::vector<uint8_t> keep(static_cast<size_t>(E));
  for (int64_t e = 0; e < E; ++e) keep[size_t(e)] = valid[size_t(sensors[size_t(e)])];
  const Tensor<Real> padded = ag::concat<Real>({v, ag::slice(v, 1, frames - 2, frames - 1)}, 1);
  return ag::where(ag::Mask(ag::Shape{1, 1, E, 1}, keep), padded, Tensor<Real>::zeros({1}));
}

namespace {

// The unweighted terms of one sample's prediction q_pred [B, T, J, 6], each a mean over its windows.
template <typename Real>
LossTerms<Real> sample_terms(const Tensor<Real>& q_pred, const PreparedSample<Real>& p, const Sample<Real>& s) {
  const int64_t B = s.q_source.dim(0), frames = s.q_source.dim(1), N = B * frames;
  LossTerms<Real> out;
  const Tensor<Real> root_a = ag::reshape(s.root_source, {N, 3});
  const Tensor<Real> root_b = ag::mul_scalar(root_a, Real(s.target->hip_height / s.source->hip_height));
  const Tensor<Real> transforms_b =
      pose_skeleton(*s.rig_target, rot6d_to_matrix(ag::reshape(q_pred, {N, kJoints, 6})), root_b);
  const PosedSensors<Real> posed_b = pose_sensors(*s.rig_target, transforms_b);
  const DmiPairs target_pairs = restrict_to_target(p.pairs, s.rig_target->valid);
  std::array<Tensor<Real>, kGroups> d_pred;
  for (int g = 0; g < kGroups; ++g) d_pred[g] = pair_vectors(posed_b, target_pairs.groups[g]);
  out.dmi_pairs = target_pairs.valid_count();

  out.rec = loss_rec(q_pred, s.q_source);
  out.spine = loss_spine(q_pred, s.q_source);
  out.dmi = loss_dmi(p.d_source, d_pred, target_pairs, B);
  out.global_pose = loss_ee(joint_rotations(transforms_b, global_pose_joints()),
                            joint_rotations(p.transforms_a, global_pose_joints()));
  if (s.q_teacher.defined()) {
    AG_CHECK(s.q_teacher.shape() == q_pred.shape(), "prediction_loss: a teacher of shape ", s.q_teacher.shape(),
             " for a prediction of shape ", q_pred.shape());
    Tensor<Real> sensors_teacher;
    {
      ag::NoGradGuard no_grad;
      sensors_teacher =
          pose_sensors(*s.rig_target, pose_skeleton(*s.rig_target, rot6d_to_matrix(ag::reshape(s.q_teacher, {N, kJoints, 6})),
                                                    root_b))
              .p;
    }
    out.distill = loss_distill(q_pred, s.q_teacher, posed_b.p, sensors_teacher, s.rig_target->arm_radius);
  }
  const std::vector<int64_t> ends = end_effector_sensors(s.rig_source->sensor_bones, s.rig_source->valid, s.rig_target->valid);
  if (frames > 1 && !ends.empty()) {
    out.ee_velocity = loss_rec(sensor_velocities(posed_b.p, root_b, ends, B, s.target->height),
                               sensor_velocities(p.sensors_a, root_a, ends, B, s.source->height));
  } else {
    out.ee_velocity = Tensor<Real>::scalar(0);
  }
  return out;
}

}  // namespace

template <typename Real>
Tensor<Real> loss_distill(const Tensor<Real>& q_pred, const Tensor<Real>& q_teacher, const Tensor<Real>& sensors_pred,
                          const Tensor<Real>& sensors_teacher, double arm_radius) {
  AG_CHECK(arm_radius > 0, "loss_distill: the arm radius is ", arm_radius);
  AG_CHECK(sensors_pred.shape() == sensors_teacher.shape(), "loss_distill: sensors of shapes ", sensors_pred.shape(),
           " and ", sensors_teacher.shape());
  const Tensor<Real> rotations = loss_rec(q_pred, q_teacher);
  const Tensor<Real> apart = ag::mul_scalar(ag::sub(sensors_pred, sensors_teacher), Real(1 / arm_radius));
  // Mean over sensors of the squared distance: 3 x the mean over their coordinates.
  return ag::add(rotations, ag::mul_scalar(ag::mean(ag::mul(apart, apart)), Real(3)));
}

template <typename Real>
LossTerms<Real> prediction_loss(const Tensor<Real>& q_pred, const PreparedBatch<Real>& p,
                                const std::vector<Sample<Real>>& batch, nn::TemporalDiscriminator<Real>* discriminator,
                                const LossWeights& w, const BatchTotals& totals) {
  AG_CHECK(p.samples.size() == batch.size(), "prediction_loss: ", p.samples.size(), " prepared samples for ",
           batch.size());
  const int64_t windows = q_pred.dim(0), frames = q_pred.dim(1);
  LossTerms<Real> out;
  out.q_pred = q_pred;
  const std::array<Tensor<Real>*, kLossTerms> terms = out.values();  // adv is summed apart, below
  for (Tensor<Real>* t : terms) *t = Tensor<Real>::scalar(0);
  out.distill = Tensor<Real>::scalar(0);
  int64_t taught = 0;  // windows with a teacher
  for (const Sample<Real>& s : batch)
    if (s.q_teacher.defined()) taught += s.q_source.dim(0);
  const int64_t all_windows = totals.windows > 0 ? totals.windows : windows;
  const int64_t all_taught = totals.taught > 0 ? totals.taught : taught;
  int64_t first = 0;
  for (size_t k = 0; k < batch.size(); ++k) {
    const int64_t B = batch[k].q_source.dim(0);
    AG_CHECK(first + B <= windows, "prediction_loss: ", windows, " predicted windows for more samples");
    const LossTerms<Real> one = sample_terms(ag::slice(q_pred, 0, first, first + B), *p.samples[k], batch[k]);
    const std::array<const Tensor<Real>*, kLossTerms> values = one.values();
    const Real share = Real(double(B) / double(all_windows));  // each term is then the mean over all windows
    for (int t = 0; t < kLossTerms; ++t)
      if (t != kAdvTerm) *terms[t] = ag::add(*terms[t], ag::mul_scalar(*values[t], share));
    if (one.distill.defined())
      out.distill = ag::add(out.distill, ag::mul_scalar(one.distill, Real(double(B) / double(all_taught))));
    out.dmi_pairs += one.dmi_pairs;
    first += B;
  }
  AG_CHECK(first == windows, "prediction_loss: ", windows, " predicted windows for ", first);
  const std::array<double, kLossTerms> weights = w.values();
  out.total = ag::mul_scalar(*terms[0], Real(weights[0]));
  for (int t = 1; t < kLossTerms; ++t)
    if (t != kAdvTerm) out.total = ag::add(out.total, ag::mul_scalar(*terms[t], Real(weights[t])));
  if (w.distill > 0 && taught > 0) out.total = ag::add(out.total, ag::mul_scalar(out.distill, Real(w.distill)));
  if (discriminator) {
    out.adv = loss_adv_generator(discriminator->forward(ag::reshape(q_pred, {windows, frames, kJoints * 6})));
    if (all_windows != windows) out.adv = ag::mul_scalar(out.adv, Real(double(windows) / double(all_windows)));
    out.total = ag::add(out.total, ag::mul_scalar(out.adv, Real(w.adv)));
  } else {
    out.adv = Tensor<Real>::scalar(0);
  }
  return out;
}

template <typename Real>
std::array<double, LossWeights::kTerms> output_gradient_norms(const Tensor<Real>& q_pred, const PreparedBatch<Real>& p,
                                                              const std::vector<Sample<Real>>& batch,
                                                              nn::TemporalDiscriminator<Real>* discriminator,
                                                              const LossWeights& w) {
  std::array<double, LossWeights::kTerms> norms{};
  const std::array<double, LossWeights::kTerms> given = w.values();
  constexpr int kAdv = 2;
  for (int k = 0; k < LossWeights::kTerms; ++k) {
    if (k == kAdv && !discriminator) continue;
    LossWeights only{0, 0, 0, 0, 0, 0};
    *only.values()[k] = given[k];
    Tensor<Real> q = q_pred.detach();
    q.set_requires_grad(true);
    prediction_loss(q, p, batch, k == kAdv ? discriminator : nullptr, only).total.backward();
    double sum = 0;
    for (const Real v : q.grad().to_vector()) sum += double(v) * double(v);
    norms[k] = std::sqrt(sum);
  }
  return norms;
}

template <typename Real>
double distill_gradient_norm(const Tensor<Real>& q_pred, const PreparedBatch<Real>& p,
                             const std::vector<Sample<Real>>& batch, double weight) {
  LossWeights only{0, 0, 0, 0, 0, 0};
  only.distill = weight;
  Tensor<Real> q = q_pred.detach();
  q.set_requires_grad(true);
  Tensor<Real> total = prediction_loss<Real>(q, p, batch, nullptr, only).total;
  if (!total.requires_grad()) return 0;  // no teacher: the total is a constant 0
  total.backward();
  double sum = 0;
  for (const Real v : q.grad().to_vector()) sum += double(v) * double(v);
  return std::sqrt(sum);
}

template <typename Real>
LossTerms<Real> generator_loss(MeshRetModel<Real>& model, nn::TemporalDiscriminator<Real>* discriminator,
                               const std::vector<Sample<Real>>& batch, const LossWeights& w) {
  PreparedBatch<Real> p;
  prepare_batch(batch, model.layout(), p);
  return prediction_loss(model.forward(p.in), p, batch, discriminator, w);
}

#define MESHRET_INSTANTIATE(Real)                                                                                      \
  template Tensor<Real> loss_rec(const Tensor<Real>&, const Tensor<Real>&);                                            \
  template Tensor<Real> loss_spine(const Tensor<Real>&, const Tensor<Real>&);                                          \
  template Tensor<Real> loss_dmi(const std::array<Tensor<Real>, kGroups>&, const std::array<Tensor<Real>, kGroups>&,   \
                                 const DmiPairs&, int64_t);                                                            \
  template Tensor<Real> loss_ee(const Tensor<Real>&, const Tensor<Real>&);                                             \
  template Tensor<Real> loss_distill(const Tensor<Real>&, const Tensor<Real>&, const Tensor<Real>&,                    \
                                     const Tensor<Real>&, double);                                                     \
  template Tensor<Real> sensor_velocities(const Tensor<Real>&, const Tensor<Real>&, const std::vector<int64_t>&,       \
                                          int64_t, double);                                                            \
  template Tensor<Real> end_effector_velocity_input(const Tensor<Real>&, const Tensor<Real>&, const std::vector<int>&, \
                                                    const std::vector<uint8_t>&, int64_t, double);                     \
  template Tensor<Real> softplus(const Tensor<Real>&);                                                                 \
  template Tensor<Real> loss_adv_generator(const Tensor<Real>&);                                                       \
  template Tensor<Real> loss_adv_discriminator(const Tensor<Real>&, const Tensor<Real>&);                              \
  template void prepare_sample(const Sample<Real>&, const DmiLayout&, PreparedSample<Real>&);                          \
  template void prepare_batch(const std::vector<Sample<Real>>&, const DmiLayout&, PreparedBatch<Real>&);               \
  template Tensor<Real> predict(MeshRetModel<Real>&, const Sample<Real>&);                                             \
  template LossTerms<Real> prediction_loss(const Tensor<Real>&, const PreparedBatch<Real>&,                            \
                                           const std::vector<Sample<Real>>&, nn::TemporalDiscriminator<Real>*,         \
                                           const LossWeights&, const BatchTotals&);                                    \
  template double distill_gradient_norm(const Tensor<Real>&, const PreparedBatch<Real>&,                               \
                                        const std::vector<Sample<Real>>&, double);                                     \
  template LossTerms<Real> generator_loss(MeshRetModel<Real>&, nn::TemporalDiscriminator<Real>*,                       \
                                          const std::vector<Sample<Real>>&, const LossWeights&);                       \
  template std::array<double, LossWeights::kTerms> output_gradient_norms(                                              \
      const Tensor<Real>&, const PreparedBatch<Real>&, const std::vector<Sample<Real>>&,                               \
      nn::TemporalDiscriminator<Real>*, const LossWeights&);
MESHRET_INSTANTIATE(float)
MESHRET_INSTANTIATE(double)

}  // namespace meshret
