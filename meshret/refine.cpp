#include "meshret/refine.h"

#include <algorithm>

#include "nn/optim.h"

namespace meshret {

namespace {

// The paper's metric's "in touch": a source pair closer than a tenth of the limb diameter.
constexpr double kTouch = 0.1;

template <typename Real>
Tensor<Real> mean_square(const Tensor<Real>& x) {
  return ag::mean(ag::mul(x, x));
}

}  // namespace

template <typename Real>
std::array<Tensor<Real>, kGroups> surface_contact_targets(const std::array<Tensor<Real>, kGroups>& d_source,
                                                          const SensorSet& sa, double inside_band,
                                                          double surface_offset) {
  std::array<Tensor<Real>, kGroups> out;
  const Real offset = Real(surface_offset * sa.arm_radius);
  for (int g = 0; g < kGroups; ++g) {
    const Real band = Real(inside_band * sa.limb_diameter[int(interaction_groups()[g].side)]);
    std::vector<Real> v = d_source[g].detach().to_vector();
    for (size_t q = 0; q + 2 < v.size(); q += 3) {
      const Real x = v[q], y = v[q + 1], z = v[q + 2];
      if (z < 0 && x * x + y * y + z * z < band * band) v[q + 2] = offset;
    }
    out[g] = Tensor<Real>::from_values(d_source[g].shape(), v);
  }
  return out;
}

template <typename Real>
Tensor<Real> refined_rotations(const Tensor<Real>& start_local, const Tensor<Real>& residual) {
  const int64_t frames = start_local.dim(0);
  AG_CHECK(start_local.shape() == ag::Shape({frames, kJoints, 3, 3}) &&
               residual.shape() == ag::Shape({frames, kJoints - 1, 3}),
           "refined_rotations: start ", start_local.shape(), " and residual ", residual.shape(), " (expected [T, ",
           kJoints, ", 3, 3] and [T, ", kJoints - 1, ", 3])");
  const Tensor<Real> root = ag::slice(start_local, 1, 0, 1);
  const Tensor<Real> rest = ag::matmul(ag::slice(start_local, 1, 1, kJoints), ag::axis_angle_to_matrix(residual));
  return ag::concat<Real>({root, rest}, 1);
}

template <typename Real>
Tensor<Real> lifted_root(const Tensor<Real>& root_target, const Tensor<Real>& lift, double scale) {
  const int64_t frames = root_target.dim(0);
  AG_CHECK(root_target.shape() == ag::Shape({frames, 3}) && lift.shape() == ag::Shape({frames}),
           "lifted_root: root ", root_target.shape(), " and lift ", lift.shape(), " (expected [T, 3] and [T])");
  const Tensor<Real> zero = Tensor<Real>::zeros({frames, 1});
  const Tensor<Real> up = ag::mul_scalar(ag::reshape(lift, {frames, 1}), Real(scale));
  return ag::add(root_target, ag::concat<Real>({zero, up, zero}, 1));
}

template <typename Real>
RefineTargets<Real> refine_targets(const RefineProblem<Real>& pr, const RefineOptions& o) {
  ag::NoGradGuard no_grad;
  const Sample<Real>& s = *pr.sample;
  const int64_t frames = pr.q_start.dim(1);
  AG_CHECK(pr.q_start.shape() == ag::Shape({1, frames, kJoints, 6}) && s.q_source.shape() == pr.q_start.shape(),
           "refine: the start ", pr.q_start.shape(), " and the source ", s.q_source.shape(),
           " must both be one window [1, T, 22, 6]");
  RefineTargets<Real> t;
  const std::array<Tensor<Real>, kGroups> d_clean =
      surface_contact_targets(pr.prepared->d_source, *pr.sensors_source, o.inside_band, o.surface_offset);
  const DmiPairs target_pairs = restrict_to_target(pr.prepared->pairs, s.rig_target->valid);
  t.start_local = rot6d_to_matrix(ag::reshape(pr.q_start, {frames, kJoints, 6}));
  t.root_target =
      ag::mul_scalar(ag::reshape(s.root_source, {frames, 3}), Real(s.target->hip_height / s.source->hip_height));
  const Tensor<Real> transforms = pose_skeleton(*s.rig_target, t.start_local, t.root_target);
  t.start_positions = ag::slice(transforms, 3, 3, 4);
  const PosedSensors<Real> posed = pose_sensors(*s.rig_target, transforms);
  // Copy's pose (the source's rotations on the target), for the contact gate below. A start that
  // is Copy itself needs no second posing.
  const bool start_is_copy =
      std::equal(pr.q_start.data(), pr.q_start.data() + pr.q_start.numel(), s.q_source.data());
  const PosedSensors<Real> posed_copy =
      start_is_copy
          ? posed
          : pose_sensors(*s.rig_target,
                         pose_skeleton(*s.rig_target, rot6d_to_matrix(ag::reshape(s.q_source, {frames, kJoints, 6})),
                                       t.root_target));
  const int64_t S = posed.p.dim(1);
  const double scale = s.target->height / s.source->height;
  auto length = [](const Real* v) { return std::sqrt(double(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])); };
  for (int g = 0; g < kGroups; ++g) {
    const int side = int(interaction_groups()[g].side);
    const double diameter_a = pr.sensors_source->limb_diameter[side];
    const double diameter_b = pr.sensors_target->limb_diameter[side];
    const GroupPairs& gp = target_pairs.groups[g];
    const int64_t per_frame = gp.K * gp.P;
    const Real* da = pr.prepared->d_source[g].data();
    const Real* dc = d_clean[g].data();
    std::vector<Real> directions, distances;
    ListedPairs<Real> contact;
    for (size_t q = 0; q < gp.valid.size(); ++q) {
      if (!gp.valid[q]) continue;
      const double la = length(da + 3 * q);
      if (la >= std::max(o.dmi_band, kTouch) * diameter_a) continue;
      const int64_t n = int64_t(q) / per_frame;
      const int64_t i = n * S + gp.i[q], j = n * S + gp.j[q];
      if (la < o.dmi_band * diameter_a) {
        t.near[g].i.push_back(i), t.near[g].j.push_back(j);
        directions.insert(directions.end(), dc + 3 * q, dc + 3 * q + 3);
      }
      if (la < kTouch * diameter_a) {
        contact.i.push_back(i), contact.j.push_back(j);
        distances.push_back(Real(length(dc + 3 * q) * scale));
      }
    }
    t.near[g].target = Tensor<Real>::from_values({t.near[g].size(), 3}, directions);
    // Touching in the source: pulled in only where the start or Copy is within the gate. The gate
    // leaves out the contacts that only a re-posed limb could reach; whether one can be reached is
    // a property of the motion on this body, which Copy's pose shows. A network's start may have
    // moved a hand away from a contact that Copy nearly keeps (Mousey's Gangnam_Style onto Ortiz,
    // docs/QUALITY.md): gated on the start alone, that contact was never pulled in again.
    if (contact.size() > 0) {
      const Tensor<Real> d_start = pair_vectors_at(posed, contact.i, contact.j);
      const Tensor<Real> d_copy = pair_vectors_at(posed_copy, contact.i, contact.j);
      std::vector<Real> kept;
      for (int64_t m = 0; m < contact.size(); ++m)
        if (std::min(length(d_start.data() + 3 * m), length(d_copy.data() + 3 * m)) < o.contact_gate * diameter_b) {
          t.contact[g].i.push_back(contact.i[m]), t.contact[g].j.push_back(contact.j[m]);
          kept.push_back(distances[m]);
        }
      distances = kept;
    }
    t.contact[g].target = Tensor<Real>::from_values({t.contact[g].size()}, distances);
  }
  t.obstacles = nearest_obstacles(*pr.obstacle, *pr.queries, transforms);
  t.obstacle_lift = Tensor<Real>::zeros({frames});
  if (o.weights.feet != 0) {
    AG_CHECK(pr.feet, "refine: a feet weight of ", o.weights.feet, " needs the target's foot points");
    t.planted = planted_frames(*s.source, ag::reshape(pr.prepared->transforms_a, {frames, kJoints, 3, 4}),
                               o.frame_time, o.foot_contact);
  }
  return t;
}

template <typename Real>
RefineTerms<Real> refine_objective(const RefineProblem<Real>& pr, const RefineTargets<Real>& t,
                                   const Tensor<Real>& residual, const Tensor<Real>& lift, const RefineOptions& o) {
  const Sample<Real>& s = *pr.sample;
  const RefineWeights& w = o.weights;
  const int64_t frames = residual.dim(0);
  RefineTerms<Real> out;
  const double lift_cm = o.root_scale * s.target->height;
  const Tensor<Real> rotations = refined_rotations(t.start_local, residual);
  const Tensor<Real> transforms = pose_skeleton(*s.rig_target, rotations, lifted_root(t.root_target, lift, lift_cm));
  const PosedSensors<Real> posed = pose_sensors(*s.rig_target, transforms);
  // The dmi term: per group the mean of 1 - cos over its near pairs (loss_dmi with one sample).
  out.dmi = Tensor<Real>::scalar(0);
  for (int g = 0; g < kGroups; ++g) {
    const int64_t n = t.near[g].size();
    if (n == 0) continue;
    const Tensor<Real> cos =
        ag::cosine_similarity(t.near[g].target, pair_vectors_at(posed, t.near[g].i, t.near[g].j), -1);
    out.dmi = ag::add(out.dmi, ag::add_scalar(ag::neg(ag::mean(cos)), Real(1)));
  }
  // The contact term is the paper's metric on the pairs allowed to be pulled in.
  out.contact = Tensor<Real>::scalar(0);
  for (int g = 0; g < kGroups; ++g) {
    const int64_t n = t.contact[g].size();
    if (n == 0) continue;
    const double diameter_b = pr.sensors_target->limb_diameter[int(interaction_groups()[g].side)];
    const Tensor<Real> d = pair_vectors_at(posed, t.contact[g].i, t.contact[g].j);
    const Tensor<Real> excess =
        ag::mul_scalar(ag::relu(ag::sub(ag::norm(d, -1), t.contact[g].target)), Real(1 / diameter_b));
    out.contact = ag::add(out.contact, ag::sum(ag::mul(excess, excess)));
    out.contact_pairs += n;
  }
  if (out.contact_pairs) out.contact = ag::mul_scalar(out.contact, Real(1) / Real(out.contact_pairs));

  const double R = pr.sensors_target->arm_radius;
  // The torso's nearest points are frozen between refreshes, at the root lift of the last
  // refresh. Posed at the current lift, the arms would move against them while the real torso
  // moves along, and the penetration term would sink or raise the whole body to get the arms
  // out of it; so the arms are posed at the obstacles' lift, which no parameter moves.
  const Tensor<Real> transforms_at_obstacles =
      pose_skeleton(*s.rig_target, rotations, lifted_root(t.root_target, t.obstacle_lift, lift_cm));
  out.penetration = penetration_penalty(*pr.queries, t.obstacles, transforms_at_obstacles, R, o.margin);
  out.ee = loss_ee(end_effector_rotations(transforms), end_effector_rotations(pr.prepared->transforms_a));
  out.pose = ag::mul_scalar(mean_square(ag::sub(ag::slice(transforms, 3, 3, 4), t.start_positions)), Real(3 / (R * R)));
  out.spine = mean_square(ag::slice(residual, 1, 0, 3));  // joints 1-3: Spine, Spine1, Spine2
  out.size = mean_square(residual);
  // Second differences in time along axis 0.
  auto bend = [frames](const Tensor<Real>& x) {
    return ag::add(ag::sub(ag::slice(x, 0, 2, frames), ag::mul_scalar(ag::slice(x, 0, 1, frames - 1), Real(2))),
                   ag::slice(x, 0, 0, frames - 2));
  };
  out.smooth = frames >= 3
                   ? ag::add(mean_square(bend(residual)), mean_square(ag::mul_scalar(bend(lift), Real(lift_cm / R))))
                   : Tensor<Real>::scalar(0);
  out.feet = w.feet != 0 ? foot_penalty(*pr.feet, t.planted, transforms, R, o.foot_speed, o.foot_below)
                         : Tensor<Real>::scalar(0);
  const std::pair<const Tensor<Real>*, double> weighted[] = {
      {&out.dmi, w.dmi},   {&out.contact, w.contact}, {&out.penetration, w.penetration},
      {&out.ee, w.ee},     {&out.pose, w.pose},       {&out.spine, w.spine},
      {&out.size, w.size}, {&out.smooth, w.smooth},   {&out.feet, w.feet}};
  out.total = Tensor<Real>::scalar(0);
  for (const auto& [term, weight] : weighted)
    if (weight != 0) out.total = ag::add(out.total, ag::mul_scalar(*term, Real(weight)));
  return out;
}

template <typename Real>
RefineResult<Real> refine_window(const RefineProblem<Real>& pr, const RefineOptions& o) {
  return refine_window(pr, o, refine_targets(pr, o));
}

template <typename Real>
RefineResult<Real> refine_window(const RefineProblem<Real>& pr, const RefineOptions& o, RefineTargets<Real> targets) {
  const int64_t frames = pr.q_start.dim(1);
  const double lift_cm = o.root_scale * pr.sample->target->height;
  // Adam moves u; the residual is u with the legs' rows scaled by leg_step.
  std::vector<Real> step(kJoints - 1, Real(1));
  for (int j = geo::LeftUpLeg; j <= geo::RightToeBase; ++j) step[size_t(j - 1)] = Real(o.leg_step);
  const Tensor<Real> scale = Tensor<Real>::from_values({1, kJoints - 1, 1}, step);
  Tensor<Real> u = Tensor<Real>::zeros({frames, kJoints - 1, 3});
  Tensor<Real> lift = Tensor<Real>::zeros({frames});
  u.set_requires_grad(true);
  // The root stays where it is without the foot term: nothing else asks it to move, and Adam
  // would turn rounding noise in its gradient into full steps.
  std::vector<std::pair<std::string, Tensor<Real>*>> parameters{{"residual", &u}};
  if (o.weights.feet != 0) {
    lift.set_requires_grad(true);
    parameters.push_back({"lift", &lift});
  }
  nn::Adam<Real> adam(parameters, nn::AdamOptions{.lr = o.lr});
  for (int k = 0; k < o.iterations; ++k) {
    if (k > 0 && o.refresh_every > 0 && k % o.refresh_every == 0) {
      ag::NoGradGuard no_grad;
      const Tensor<Real> transforms =
          pose_skeleton(*pr.sample->rig_target, refined_rotations(targets.start_local, ag::mul(u, scale)),
                        lifted_root(targets.root_target, lift, lift_cm));
      targets.obstacles = nearest_obstacles(*pr.obstacle, *pr.queries, transforms, ObstacleNormal::Interpolated,
                                            targets.obstacles.face);
      targets.obstacle_lift = lift.detach();
    }
    refine_objective(pr, targets, ag::mul(u, scale), lift, o).total.backward();
    adam.step();
    adam.zero_grad();
  }
  ag::NoGradGuard no_grad;
  return {ag::reshape(matrix_to_rot6d(refined_rotations(targets.start_local, ag::mul(u.detach(), scale))),
                      {1, frames, kJoints, 6}),
          ag::mul_scalar(lift.detach(), Real(lift_cm))};
}

#define MESHRET_INSTANTIATE(Real)                                                                              \
  template std::array<Tensor<Real>, kGroups> surface_contact_targets(const std::array<Tensor<Real>, kGroups>&, \
                                                                     const SensorSet&, double, double);        \
  template Tensor<Real> refined_rotations(const Tensor<Real>&, const Tensor<Real>&);                           \
  template Tensor<Real> lifted_root(const Tensor<Real>&, const Tensor<Real>&, double);                         \
  template RefineTargets<Real> refine_targets(const RefineProblem<Real>&, const RefineOptions&);               \
  template RefineTerms<Real> refine_objective(const RefineProblem<Real>&, const RefineTargets<Real>&,          \
                                              const Tensor<Real>&, const Tensor<Real>&, const RefineOptions&); \
  template RefineResult<Real> refine_window(const RefineProblem<Real>&, const RefineOptions&);                  \
  template RefineResult<Real> refine_window(const RefineProblem<Real>&, const RefineOptions&, RefineTargets<Real>);
MESHRET_INSTANTIATE(float)
MESHRET_INSTANTIATE(double)

}  // namespace meshret
