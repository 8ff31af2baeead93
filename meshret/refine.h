#pragma once
// Geometry-aware refinement at retarget time: the target rotations of one window, starting from
// Copy or from the network's output, optimised directly (Adam on per-frame axis-angle residuals
// of the 21 non-root joints) under an objective that keeps the source's contacts and forbids
// penetration. The network alone cannot reach the losses' own optimum in a CPU training budget,
// and Mixamo's source clips interpenetrate, so a loss that copies their interactions copies
// their penetration; refinement does both corrections where the user needs them.
//
// The objective, every term a weight of RefineWeights:
//   dmi          per group the mean of 1 - cos(d_A', d_B) over the pairs valid on both that are
//                near in the source (|d_A| < dmi_band D_A), summed over the groups (loss_dmi),
//                against cleaned targets d_A' (surface_contact_targets): a source pair that is
//                inside the body asks for a surface contact instead. Far pairs are left out: their
//                directions follow the whole pose, and asking for them re-poses every limb (the
//                legs, the head) where only the contacts and penetrations need a correction;
//   contact      over the pairs in touch in the source (|d_A| < 0.1 D_A, the paper's metric's
//                threshold) whose distance on the target, at the start or in Copy's pose, is
//                within contact_gate D_B:
//                the mean of (max(0, |d_B| - |d_A'| h_B / h_A) / D_B)^2, the metric itself;
//   penetration  the arms against the torso and head (meshret/penetration.h), R the target's
//                arm radius;
//   ee           the end effectors' world rotations against the source's (loss_ee);
//   pose         the mean over frames and joints of |x_j - x_j,start|^2 / R_B^2, how far the
//                joints move (what the MSE against a Copy-like ground truth sees): it makes a
//                correction at the wrist cheaper than the same angle at the shoulder;
//   spine        the mean squared residual of Spine, Spine1, Spine2;
//   size         the mean squared residual;
//   smooth       the mean squared second difference of the residual in time (no jitter), plus
//                that of the root lift over R_B;
//   feet         where the source's foot is planted, the target's held still and on the floor,
//                and at every frame kept out of it (meshret/foot_term.h).
// With a feet weight, the root may move vertically: a per-frame lift of the target's root (the
// 21 joints' residuals alone cannot bring both feet down when the legs are shorter), counted by
// the pose term like any other joint displacement.
//
// Legend: T frames of the window, J = 22 joints, R6 the 6-D rotation [.., 6].

#include "meshret/foot_term.h"
#include "meshret/losses.h"
#include "meshret/penetration.h"

namespace meshret {

struct RefineWeights {
  // First chosen on the real Mousey/Ortiz pairs (docs/RESULTS.md, "The refinement before the
  // guard"); the pose weight keeps the joints near the start. The penetration weight was chosen
  // again on the validation split of training characters (docs/QUALITY.md, "The penetration
  // weight"): 10 -> 40 lowers contact and penetration on it, and more would move the joints
  // further from Copy than the sweep's rule allows (it stands in for the MSE to a ground truth).
  double dmi = 1, contact = 40, penetration = 40, ee = 1, pose = 5, spine = 100, size = 100, smooth = 20;
  // Chosen on the same pairs against the foot metrics (first 60 frames; docs/RESULTS.md):
  // from 3 to 30 the skating stays within 1 % (0.028 h/s against Copy's 0.085) and the floor
  // penetration falls (0.00083 to 0.00060 h); 10 holds both without moving the hand metrics.
  double feet = 10;
  static constexpr int kTerms = 9;
  // In the order of --refine-weights: dmi, contact, penetration, ee, pose, spine, size, smooth, feet.
  std::array<double*, kTerms> values() { return {&dmi, &contact, &penetration, &ee, &pose, &spine, &size, &smooth, &feet}; }
};

struct RefineOptions {
  int iterations = 20;       // Adam steps per window (retarget's default); 0 leaves the start unchanged
  double lr = 0.02;          // radians
  // The legs' residuals (hips to toes) move at this fraction of lr per Adam step. A planted foot
  // is 80 cm from the hip, where a step of 0.02 rad is 1.6 cm; Adam steps every frame's residual
  // by about lr whatever the gradient's size, so neighbouring frames jitter by that much: a
  // slide of up to 50 cm/s, more than Copy's feet skate (docs/RESULTS.md).
  double leg_step = 0.1;
  int refresh_every = 5;     // nearest obstacle points found anew every this many steps
  double contact_gate = 8;   // x D_B: contacts are pulled only where the start or Copy is this close
                             // (8 chosen on the validation split, docs/QUALITY.md: 2 dropped most of an
                             // obese target's contacts, which Copy misses by more)
  double dmi_band = 1;       // x D_A: pairs nearer than this in the source enter the dmi term
  double inside_band = 0.5;  // x D_A: an inside source pair closer than this is cleaned
  double surface_offset = 0.05;  // x R_A: where a cleaned pair sits in front of the surface
  double margin = 0.05;          // of the penetration term, x R_B
  // The root lift's variable is in units of root_scale x h_B, so that one Adam step of lr moves
  // the root by lr x root_scale x h_B (0.34 cm on a 170 cm character at the defaults).
  double root_scale = 0.1;
  double frame_time = 1.0 / 30;  // of the windows (retarget refines at 30 fps)
  FootContactOptions foot_contact;  // when the source's foot is planted
  double foot_speed = 10;           // the feet term's speed weight (foot_penalty)
  double foot_below = 10;           // and its below-the-floor weight (docs/RESULTS.md)
  RefineWeights weights;
};

// The cleaned DMI targets: d_A where the pair is outside; where the observed point lies behind
// the observer's surface (normal component d.z < 0) within inside_band x the observer limb's
// diameter, the surface contact (d.x, d.y, surface_offset x R_A) instead of the inside offset.
// d_source: per group [N, K, P, 3] pair vectors in the observers' frames (unit: cm).
template <typename Real>
std::array<Tensor<Real>, kGroups> surface_contact_targets(const std::array<Tensor<Real>, kGroups>& d_source,
                                                          const SensorSet& sensors_source, double inside_band,
                                                          double surface_offset);

// One window to refine: the prepared sample (source side, M_src), both characters' sensors, the
// target's penetration queries and obstacle, the starting rotations [1, T, J, 6] and the target's
// foot points (needed with a feet weight).
template <typename Real>
struct RefineProblem {
  const Sample<Real>* sample = nullptr;
  const PreparedSample<Real>* prepared = nullptr;
  const SensorSet* sensors_source = nullptr;
  const SensorSet* sensors_target = nullptr;
  const PenetrationQueries<Real>* queries = nullptr;
  const PenetrationObstacle* obstacle = nullptr;
  Tensor<Real> q_start;  // [1, T, J, 6]
  const FootPoints<Real>* feet = nullptr;
};

// The objective's terms at residuals r [T, 21, 3] and root lift [T] (weighted total and each
// unweighted term).
template <typename Real>
struct RefineTerms {
  Tensor<Real> total, dmi, contact, penetration, ee, pose, spine, size, smooth, feet;
  int64_t contact_pairs = 0;
};

// Pairs of one group listed by flat sensor indices n * S + sensor (n the frame), with a target
// per pair: a direction [M, 3] (the dmi term) or a distance [M] (the contact term). Only these
// pairs' vectors are computed on the target, a small part of the whole field.
template <typename Real>
struct ListedPairs {
  std::vector<int64_t> i, j;
  Tensor<Real> target;
  int64_t size() const { return int64_t(i.size()); }
};

// What the objective needs besides the residuals, computed once per window (data, no gradient).
template <typename Real>
struct RefineTargets {
  std::array<ListedPairs<Real>, kGroups> near;     // valid on both, near in the source; cleaned directions
  std::array<ListedPairs<Real>, kGroups> contact;  // pulled to contact; target distances on B, cm
  Tensor<Real> start_local;                        // [T, J, 3, 3]
  Tensor<Real> start_positions;                    // [T, J, 3, 1] world joint positions of the start
  Tensor<Real> root_target;                        // [T, 3]
  ObstacleTargets<Real> obstacles;                 // refreshed during the optimisation
  Tensor<Real> obstacle_lift;                      // [T] the root lift they were found at
  FootContacts planted;                           // the source's planted frames (with a feet weight)
};
template <typename Real>
RefineTargets<Real> refine_targets(const RefineProblem<Real>& problem, const RefineOptions& options);

// Local rotations [T, J, 3, 3]: the start's, each non-root joint's followed by exp of its residual.
template <typename Real>
Tensor<Real> refined_rotations(const Tensor<Real>& start_local, const Tensor<Real>& residual);

// Root positions [T, 3]: the target's root [T, 3] with its y raised by lift [T] x scale (cm per
// unit of the lift; the refinement uses root_scale x h_B).
template <typename Real>
Tensor<Real> lifted_root(const Tensor<Real>& root_target, const Tensor<Real>& lift, double scale);

template <typename Real>
RefineTerms<Real> refine_objective(const RefineProblem<Real>& problem, const RefineTargets<Real>& targets,
                                   const Tensor<Real>& residual, const Tensor<Real>& lift,
                                   const RefineOptions& options);

// The refined window: rotations [1, T, J, 6] (the root's is the start's) and the root's vertical
// offset [T] in cm (zero without a feet weight).
template <typename Real>
struct RefineResult {
  Tensor<Real> q, root_lift;
};
// Runs the optimisation.
template <typename Real>
RefineResult<Real> refine_window(const RefineProblem<Real>& problem, const RefineOptions& options);
// The same from targets already computed by refine_targets(problem, options') with options'
// differing from options in weights.dmi and weights.contact at most (the targets do not depend
// on those): the guard's weaker runs of a window (meshret/retarget.cpp) share its first run's.
template <typename Real>
RefineResult<Real> refine_window(const RefineProblem<Real>& problem, const RefineOptions& options,
                                 RefineTargets<Real> targets);

}  // namespace meshret
