#include "synth/motion_generator.h"

#include "geometry/rotation.h"
#include "synth/random.h"
#include "synth/two_bone_ik.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

namespace synth {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

const char* clip_kind_name(ClipKind k) {
  static const char* n[] = {"clap",          "hands_on_hips", "hands_on_belly", "hands_on_head",
                            "arms_crossed",  "touch_forearm", "scratch_head",   "wave",
                            "arm_swing",     "walk_in_place", "idle_sway"};
  return n[int(k)];
}

bool clip_kind_has_contact(ClipKind k) { return int(k) <= int(ClipKind::ScratchHead); }

ClipSpec random_clip_spec(uint64_t seed, ClipKind kind, const std::string& name) {
  Rng r(mix_seed(seed, 77));
  ClipSpec s;
  s.name = name;
  s.kind = kind;
  s.seed = seed;
  s.duration = std::round(r.uniform(2.0, 10.0) * 10) / 10;
  return s;
}

SemanticPoint palm_point(int hand) {
  // Hand bones point along +X (left) or -X (right); f = +Z, f x d = +Y (left) or -Y (right), so
  // the palm side (-Y in the T-pose) is phi = 1.5 pi on the left and 0.5 pi on the right.
  return {hand, 0.5, hand == geo::LeftHand ? 1.5 * M_PI : 0.5 * M_PI};
}

double max_arm_down_angle(const geo::Character& c) {
  const double shoulder_y = c.rest_joints(geo::LeftArm, 1);
  const double arm_x = c.rest_joints(geo::LeftArm, 0);
  const double length = (c.rest_joints.row(geo::LeftHand) - c.rest_joints.row(geo::LeftArm)).norm();
  double torso_x = 0, radius = 0;
  int n = 0;
  for (int v = 0; v < c.vertex_count(); ++v) {
    // The torso proper (not the shoulder caps, which join the Spine2 segment), below the armpits.
    const int j = c.vertex_joint[v];
    if ((j == geo::Hips || j == geo::Spine || j == geo::Spine1 || j == geo::Spine2) && c.V(v, 1) < shoulder_y - 0.08 * c.height)
      torso_x = std::max(torso_x, std::abs(c.V(v, 0)));
    if (c.vertex_segment[v] == geo::LeftForeArm) {
      radius += Eigen::Vector2d(c.V(v, 1) - c.rest_joints(geo::LeftForeArm, 1), c.V(v, 2) - c.rest_joints(geo::LeftForeArm, 2)).norm();
      ++n;
    }
  }
  radius = n ? radius / n : 0.03 * c.height;
  // The hand hangs at x = arm_x + length cos(angle): keep it outside torso_x + radius + 1 cm.
  const double cos_min = (torso_x + radius + 1.0 - arm_x) / length;
  if (cos_min <= 0) return M_PI / 2;
  if (cos_min >= 1) return 0;
  return std::acos(cos_min);
}

Eigen::MatrixX3d scaled_root(const Eigen::MatrixX3d& root, const geo::Character& from, const geo::Character& to) {
  return root * (to.hip_height / from.hip_height);
}

namespace {

constexpr int J = geo::kMixamoJoints;
const int kHand[2] = {geo::LeftHand, geo::RightHand};

Quaterniond aa(const Vector3d& axis, double angle) { return Quaterniond(Eigen::AngleAxisd(angle, axis.normalized())); }
Quaterniond rx(double a) { return aa(Vector3d::UnitX(), a); }
Quaterniond ry(double a) { return aa(Vector3d::UnitY(), a); }
Quaterniond rz(double a) { return aa(Vector3d::UnitZ(), a); }
double deg(double d) { return d * M_PI / 180; }
double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// What the program asks of one hand in one frame.
struct HandGoal {
  bool active = false;   // solved by IK (else the free pose)
  bool contact = false;  // a full contact frame (its error is measured)
  // Target of the palm point: a semantic point on the body (anchor valid) or a point in space.
  SemanticPoint point;
  bool on_surface = false;
  bool on_other_palm = false;  // clap: the palms meet at `position`
  Vector3d position = Vector3d::Zero();   // used when !on_surface
  Vector3d palm_normal = Vector3d::Zero();  // used when !on_surface (chest frame)
  Vector3d finger_hint = Vector3d::UnitZ();  // chest frame
  Vector3d pole = Vector3d(0, -1, 0);        // chest frame
};

// The random choices of a program, drawn once per clip (identical on every performer).
struct Program {
  ClipKind kind;
  double T;  // duration, s
  // Idle layer.
  double sway_amp, sway_freq, sway_phase[6];
  double arm_down, arm_forward, elbow;
  // Contact timing: ramp in from t_in, full from t_in + ramp to t_out, out by t_out + ramp.
  double t_in, ramp, t_out;
  // Targets.
  double l[2], phi[2];
  int side;  // the acting hand for one-handed kinds (0 left, 1 right)
  double reach, height, period, separation, scratch_freq, scratch_amp;
  // Contact-free.
  double amp, freq, amp2;
};

Program draw_program(const ClipSpec& s) {
  Rng r(s.seed);
  Program p;
  p.kind = s.kind;
  p.T = (s.frames() - 1) / s.fps;
  p.sway_amp = deg(r.uniform(1.0, 3.5));
  p.sway_freq = r.uniform(0.15, 0.45);
  for (double& ph : p.sway_phase) ph = r.uniform(0, 2 * M_PI);
  p.arm_down = deg(r.uniform(62, 78));
  p.arm_forward = deg(r.uniform(0, 15));
  p.elbow = deg(r.uniform(5, 25));
  p.ramp = std::min(r.uniform(0.4, 0.8), 0.22 * p.T);
  p.t_in = r.uniform(0.1, 0.3) * std::min(p.T, 3.0) * 0.5;
  p.t_out = p.T - p.ramp - r.uniform(0.05, 0.25) * std::min(p.T, 3.0) * 0.5;
  p.side = r.below(2);
  for (int h = 0; h < 2; ++h) {
    p.l[h] = r.uniform(0, 1);  // mapped into each kind's range below
    p.phi[h] = r.uniform(-1, 1);
  }
  p.reach = r.uniform(0, 1);
  p.height = r.uniform(-1, 1);
  p.period = r.uniform(0.45, 0.8);
  p.separation = r.uniform(0.25, 0.45);
  p.scratch_freq = r.uniform(2.5, 4.0);
  p.scratch_amp = r.uniform(0.08, 0.18);
  p.amp = r.uniform(0, 1);
  p.freq = r.uniform(0, 1);
  p.amp2 = r.uniform(0, 1);
  return p;
}

// Contact weight: 0 before t_in, smooth ramp, 1 on [t_in + ramp, t_out], ramp down, 0 after.
double contact_weight(const Program& p, double t) {
  return smoothstep((t - p.t_in) / p.ramp) * (1 - smoothstep((t - p.t_out) / p.ramp));
}

// Base pose: torso sway, legs, head and free arms. Rows of Q for one frame (J x 4).
void base_pose(const Program& p, const geo::Character& c, double t, Eigen::MatrixX4d& Q, Vector3d& root) {
  Q = geo::identity_rotations(1, J);
  auto set = [&](int j, const Quaterniond& q) { Q.row(j) = geo::quat_to_row(q.normalized()); };
  const double w = 2 * M_PI * p.sway_freq * t;
  const double a = p.sway_amp;
  auto osc = [&](int i, double scale) { return scale * a * std::sin(w + p.sway_phase[i]); };
  set(geo::Spine, rx(osc(0, 0.6)) * rz(osc(1, 0.5)) * ry(osc(2, 0.5)));
  set(geo::Spine1, rx(osc(0, 0.5)) * rz(osc(1, 0.5)));
  set(geo::Spine2, rx(osc(0, 0.4)) * rz(osc(1, 0.4)) * ry(osc(2, 0.4)));
  set(geo::Neck, rx(osc(3, 0.5)));
  set(geo::Head, ry(osc(4, 1.5)) * rx(osc(3, 0.8)));
  double sway_x = 0.01 * std::sin(w + p.sway_phase[5]);
  double bob = 0;

  // Free arms: down by arm_down (no lower than this body allows), forward, elbow slightly bent.
  const double down = std::min(p.arm_down, max_arm_down_angle(c));
  double swing[2] = {0, 0}, elbow_extra[2] = {0, 0};
  if (p.kind == ClipKind::IdleSway) {
    sway_x = (0.02 + 0.03 * p.amp) * std::sin(2 * M_PI * (0.2 + 0.2 * p.freq) * t + p.sway_phase[5]);
    set(geo::Hips, rz(-4 * sway_x) * ry(osc(2, 1.0)));
    for (int h = 0; h < 2; ++h) swing[h] = osc(h, 2.0);
  }
  if (p.kind == ClipKind::WalkInPlace) {
    const double f = 0.8 + 0.5 * p.freq, lift = deg(25 + 25 * p.amp);
    for (int h = 0; h < 2; ++h) {
      const double phase = 2 * M_PI * f * t + (h ? M_PI : 0);
      const double up = lift * std::max(0.0, std::sin(phase));
      const int leg = h == 0 ? geo::LeftUpLeg : geo::RightUpLeg;
      set(leg, rx(-up));
      set(leg + 1, rx(1.8 * up));
      set(leg + 2, rx(-0.4 * up));
      swing[1 - h] = 0.8 * lift * std::sin(phase) * (0.5 + 0.5 * p.amp2);
    }
    set(geo::Hips, ry(deg(3) * std::sin(2 * M_PI * f * t)));
    bob = 0.008 * std::sin(4 * M_PI * f * t);
  }
  if (p.kind == ClipKind::ArmSwing) {
    const double f = 0.5 + 0.6 * p.freq, A = deg(30 + 40 * p.amp);
    const bool in_phase = p.side == 0;
    for (int h = 0; h < 2; ++h) {
      swing[h] = A * std::sin(2 * M_PI * f * t + (in_phase || h == 0 ? 0 : M_PI)) * smoothstep(t / 0.6) *
                 (1 - smoothstep((t - p.T + 0.6) / 0.6));
      elbow_extra[h] = deg(30) * p.amp2 * std::max(0.0, std::sin(2 * M_PI * f * t + (h ? M_PI : 0)));
    }
  }
  for (int h = 0; h < 2; ++h) {
    const double s = h == 0 ? 1.0 : -1.0;
    const int arm = h == 0 ? geo::LeftArm : geo::RightArm;
    // Down about Z (mirrored), forward about the vertical, swing about X (forward for swing > 0).
    set(arm, rx(-swing[h]) * ry(-s * p.arm_forward) * rz(-s * down));
    const Vector3d hinge = Vector3d(s, 0, 0).cross(Vector3d::UnitZ());
    set(arm + 1, aa(hinge, p.elbow + elbow_extra[h]));
  }
  if (p.kind == ClipKind::Wave) {
    const int h = p.side;
    const double s = h == 0 ? 1.0 : -1.0;
    const int arm = h == 0 ? geo::LeftArm : geo::RightArm;
    const double k = contact_weight(p, t);  // raise, wave, lower
    const double f = 1.5 + 1.0 * p.freq, A = deg(15 + 15 * p.amp);
    const Vector3d hinge = Vector3d(s, 0, 0).cross(Vector3d::UnitZ());
    const Quaterniond up = rz(s * deg(10 + 20 * p.amp2)) * rx(deg(-90));
    const Quaterniond fore = aa(hinge, deg(80) + A * std::sin(2 * M_PI * f * t));
    const Quaterniond q0 = geo::quat_from_row(Q.row(arm).transpose()), q1 = geo::quat_from_row(Q.row(arm + 1).transpose());
    set(arm, geo::slerp(q0, up, k));
    set(arm + 1, geo::slerp(q1, fore, k));
  }
  const double hh = c.hip_height;
  root = Vector3d(c.rest_joints(geo::Hips, 0) + sway_x * hh, c.floor_y + hh * (1 + bob), c.rest_joints(geo::Hips, 2));
}

// The hand goals of a contact program at time t.
void hand_goals(const Program& p, double t, HandGoal g[2]) {
  const double w = contact_weight(p, t);
  for (int h = 0; h < 2; ++h) g[h] = HandGoal{};
  auto both = [&](bool on) { g[0].active = g[1].active = on; };
  const bool full = w >= 1.0 - 1e-12;
  switch (p.kind) {
    case ClipKind::HandsOnHips:
      both(w > 0);
      for (int h = 0; h < 2; ++h) {
        const double s = h ? -1.0 : 1.0;
        // The waist: the lower Spine axis (the pelvis sides belong to the thighs' segments). Left
        // side (+X) is phi = 1.5 pi for a vertical axis; +delta moves to the front.
        g[h].point = {geo::Spine, 0.35 * p.l[h], h ? 0.5 * M_PI - 0.3 * (1 + p.phi[h]) : 1.5 * M_PI + 0.3 * (1 + p.phi[h])};
        g[h].on_surface = true;
        g[h].finger_hint = Vector3d(0, -0.4, 1);
        g[h].pole = Vector3d(s, 0, -0.7);
      }
      break;
    case ClipKind::HandsOnBelly:
      both(w > 0);
      for (int h = 0; h < 2; ++h) {
        const double s = h ? -1.0 : 1.0;
        g[h].point = {geo::Spine, 0.1 + 0.8 * p.l[h], -s * (0.25 + 0.35 * std::abs(p.phi[h]))};
        g[h].on_surface = true;
        g[h].finger_hint = Vector3d(-s, -0.3, 0);
        g[h].pole = Vector3d(s, -0.8, -0.4);
      }
      break;
    case ClipKind::HandsOnHead:
      both(w > 0);
      for (int h = 0; h < 2; ++h) {
        const double s = h ? -1.0 : 1.0;
        g[h].point = {geo::Head, 0.3 + 0.3 * p.l[h], (h ? 0.5 * M_PI : 1.5 * M_PI) + 0.3 * p.phi[h]};
        g[h].on_surface = true;
        g[h].finger_hint = Vector3d(0, 1, 0);
        g[h].pole = Vector3d(s, 0.3, 0.2);
      }
      break;
    case ClipKind::ArmsCrossed:
      both(w > 0);
      for (int h = 0; h < 2; ++h) {
        const double s = h ? -1.0 : 1.0;
        // The left hand on the right upper arm and the other way round; phi 0 is its front.
        g[h].point = {h ? geo::LeftArm : geo::RightArm, 0.5 + 0.35 * p.l[h], 0.4 * p.phi[h]};
        g[h].on_surface = true;
        g[h].finger_hint = Vector3d(-s, 0, 0);
        // Elbows forward and down, so that the forearms cross in front of the chest.
        g[h].pole = Vector3d(0.4 * s, -0.7, 1.0);
      }
      break;
    case ClipKind::TouchForearm: {
      both(w > 0);
      const int a = p.side, b = 1 - p.side;  // a touches b's forearm; b holds it in front
      const double sa = a ? -1.0 : 1.0, sb = -sa;
      g[b].on_surface = false;
      // In front of the lower chest: chest-frame offsets from the Spine2 joint, in units of the
      // performer's arm length (scaled in perform_clip).
      g[b].position = Vector3d(-sb * 0.05, -0.25 + 0.1 * p.height, 0.5 + 0.15 * p.reach);
      g[b].palm_normal = Vector3d(0, -1, 0);
      g[b].finger_hint = Vector3d(-sb, 0, 0.3);
      g[b].pole = Vector3d(sb, -1, -0.5);
      // The top of b's forearm: +Y in the T-pose, phi 0.5 pi on the left, 1.5 pi on the right.
      g[a].point = {b ? geo::RightForeArm : geo::LeftForeArm, 0.3 + 0.4 * p.l[a], (b ? 1.5 * M_PI : 0.5 * M_PI) + 0.3 * p.phi[a]};
      g[a].on_surface = true;
      g[a].finger_hint = Vector3d(-sa, 0, 0.5);
      g[a].pole = Vector3d(sa, -1, -0.2);
      break;
    }
    case ClipKind::ScratchHead: {
      const int a = p.side;
      const double s = a ? -1.0 : 1.0;
      g[a].active = w > 0;
      const double scratch = full ? p.scratch_amp * std::sin(2 * M_PI * p.scratch_freq * t) : 0;
      g[a].point = {geo::Head, std::clamp(0.65 + 0.2 * p.l[a] + 0.3 * scratch, 0.0, 1.0),
                    (a ? 0.5 * M_PI : 1.5 * M_PI) - s * 0.0 + 0.25 * p.phi[a] + scratch};
      g[a].on_surface = true;
      g[a].finger_hint = Vector3d(0, 1, 0.2);
      g[a].pole = Vector3d(s, 0.5, 0);
      break;
    }
    case ClipKind::Clap: {
      both(w > 0);
      // Claps every `period` seconds while the hands are up; apart by `separation` arm lengths
      // in between, together for three frames around each clap.
      double sep = p.separation;
      if (full) {
        const double u = std::fmod(t - (p.t_in + p.ramp), p.period) / p.period;
        const double d = std::min(u, 1 - u) * p.period;  // seconds to the nearest clap
        const double hold = 1.01 / 30.0;
        sep = p.separation * smoothstep((d - hold) / (0.5 * p.period - hold));
      }
      for (int h = 0; h < 2; ++h) {
        const double s = h ? -1.0 : 1.0;
        g[h].on_surface = false;
        g[h].on_other_palm = true;
        g[h].position = Vector3d(s * 0.5 * sep, -0.05 + 0.1 * p.height, 0.45 + 0.15 * p.reach);
        g[h].palm_normal = Vector3d(-s, 0, 0);
        g[h].finger_hint = Vector3d(0, 0.6, 1);
        g[h].pole = Vector3d(s, -1, -0.3);
        g[h].contact = full && sep == 0;
      }
      return;
    }
    default: return;
  }
  for (int h = 0; h < 2; ++h) g[h].contact = g[h].active && full && g[h].on_surface;
}

// Performs one clip on one rig, frame by frame: the program's base pose, then the arms solved by
// two-bone IK toward the hand goals and blended in by the contact weight, then the contacts
// measured on the final pose.
class ClipPerformer {
 public:
  ClipPerformer(const ClipSpec& spec, const AnchorRig& rig) : rig_(rig), c_(rig.character), p_(draw_program(spec)) {
    const int T = spec.frames();
    clip_.spec = spec;
    clip_.Q.resize(Eigen::Index(T) * J, 4);
    clip_.root.resize(T, 3);
    clip_.contact_error.setConstant(T, 2, -1);
    for (int h = 0; h < 2; ++h) {
      palm_[h] = find_anchor(rig, palm_point(kHand[h]));
      if (!palm_[h].valid()) clip_.targets_found = false;
      const int arm = kHand[h] - 2;
      upper_[h] = (c_.rest_joints.row(arm + 1) - c_.rest_joints.row(arm)).norm();
      lower_[h] = (c_.rest_joints.row(arm + 2) - c_.rest_joints.row(arm + 1)).norm();
      rest_dir_[h] = (c_.rest_joints.row(arm + 2) - c_.rest_joints.row(arm)).transpose().normalized();
    }
    arm_length_ = upper_[0] + lower_[0];
  }

  Clip perform() {
    const int T = clip_.spec.frames();
    for (int t = 0; t < T; ++t) {
      const double time = t / clip_.spec.fps;
      Eigen::MatrixX4d Qb;
      Vector3d root;
      base_pose(p_, c_, time, Qb, root);
      Frame f;
      if (clip_kind_has_contact(p_.kind)) hand_goals(p_, time, f.goal);
      Eigen::MatrixX4d Qk = Qb;
      if ((f.goal[0].active || f.goal[1].active) && clip_.targets_found) solve_arms(root, f, Qk);
      const Eigen::MatrixX4d Q = blended(f, time, Qb, Qk);
      clip_.Q.middleRows(Eigen::Index(t) * J, J) = Q;
      clip_.root.row(t) = root.transpose();
      evaluate(Q, root, f);
      measure_contacts(t, f);
    }
    for (int h = 0; h < 2; ++h) close_interval(h, T - 1);
    std::sort(clip_.contacts.begin(), clip_.contacts.end(), [](const ContactInterval& a, const ContactInterval& b) {
      return a.first != b.first ? a.first < b.first : a.hand < b.hand;
    });
    return clip_;
  }

 private:
  // One frame's goals, and where its hands' targets and palms are on the pose last evaluated.
  struct Frame {
    HandGoal goal[2];
    Vector3d target[2], palm_pos[2];
  };
  // A contact under way: its first frame and its target.
  struct Interval {
    int first = -1;
    SemanticPoint s;
  };
  struct CachedAnchor {
    SemanticPoint s;
    SurfaceAnchor a;
  };
  static constexpr double kClearance = 0.2;

  // The semantic targets are found once per distinct point (scratching moves them every frame).
  SurfaceAnchor anchor_of(const SemanticPoint& s) {
    for (const CachedAnchor& ca : cache_)
      if (ca.s.bone == s.bone && ca.s.l == s.l && ca.s.phi == s.phi) return ca.a;
    CachedAnchor ca{s, find_anchor(rig_, s)};
    if (!ca.a.valid()) clip_.targets_found = false;
    cache_.push_back(ca);
    if (cache_.size() > 64) cache_.erase(cache_.begin());
    return ca.a;
  }

  // Poses Q (into R_, P_) and finds the palms and the active hands' targets on that pose.
  void evaluate(const Eigen::MatrixX4d& Q, const Vector3d& root, Frame& f) {
    geo::forward_kinematics(c_.skeleton, Q, root.transpose(), R_, P_);
    const Matrix3d chest = R_[geo::Spine2];
    for (int h = 0; h < 2; ++h) {
      Vector3d n;
      if (palm_[h].valid()) posed_anchor(c_, palm_[h], R_, P_, f.palm_pos[h], n);
      if (!f.goal[h].active) continue;
      if (f.goal[h].on_surface) {
        const SurfaceAnchor a = anchor_of(f.goal[h].point);
        if (!a.valid()) {
          f.target[h] = f.palm_pos[h];
          continue;
        }
        Vector3d q, nq;
        posed_anchor(c_, a, R_, P_, q, nq);
        f.target[h] = q + kClearance * nq;
      } else {
        f.target[h] = P_.row(geo::Spine2).transpose() + chest * (arm_length_ * f.goal[h].position);
      }
    }
  }

  // A fixed point: the targets move with the pose (arms crossed: each hand's target is on the
  // other arm). Past the first steps the wrist targets are damped, which settles the mutual case
  // where plain iteration can oscillate.
  void solve_arms(const Vector3d& root, Frame& f, Eigen::MatrixX4d& Qk) {
    Vector3d wrist_prev[2];
    for (int iter = 0; iter < 100; ++iter) {
      evaluate(Qk, root, f);
      double worst = 0;
      for (int h = 0; h < 2; ++h)
        if (f.goal[h].active && iter > 0) worst = std::max(worst, (f.palm_pos[h] - f.target[h]).norm());
      if (iter > 0 && worst < 1e-4) break;
      const Matrix3d chest = R_[geo::Spine2];
      for (int h = 0; h < 2; ++h) {
        if (!f.goal[h].active) continue;
        const int hand = kHand[h], arm = hand - 2, fore = hand - 1, shoulder = hand - 3;
        // Program directions are given in the chest's frame.
        auto chest_dir = [&](const Vector3d& v) { return Vector3d(chest * v); };
        // Palm facing the surface (against its normal) or as the program says.
        Vector3d m;
        if (f.goal[h].on_surface) {
          const SurfaceAnchor a = anchor_of(f.goal[h].point);
          Vector3d q, nq;
          posed_anchor(c_, a, R_, P_, q, nq);
          m = -nq;
        } else {
          m = chest_dir(f.goal[h].palm_normal).normalized();
        }
        const Vector3d fingers = chest_dir(f.goal[h].finger_hint);
        Vector3d fv = fingers - fingers.dot(m) * m;
        if (fv.norm() < 1e-6) fv = m.unitOrthogonal();
        const Matrix3d Rhand = frame_rotation(Vector3d(0, -1, 0), rest_dir_[h], m, fv);
        // Palm offset in the hand's frame at the current pose (the palm point also carries a
        // little forearm weight, which the iteration absorbs).
        const Vector3d offset = R_[size_t(hand)].transpose() * (f.palm_pos[h] - P_.row(hand).transpose());
        Vector3d wrist = f.target[h] - Rhand * offset;
        if (iter >= 4) wrist = wrist_prev[h] + 0.5 * (wrist - wrist_prev[h]);
        wrist_prev[h] = wrist;
        const Vector3d root_arm = P_.row(arm).transpose();
        const Vector3d hinge = rest_dir_[h].cross(Vector3d::UnitZ());
        const TwoBoneIk ik =
            solve_two_bone_ik(root_arm, upper_[h], lower_[h], rest_dir_[h], hinge, wrist, chest_dir(f.goal[h].pole));
        if (!ik.reached && iter > 2) clip_.reached = false;
        const Matrix3d Rs = R_[size_t(shoulder)];
        Qk.row(arm) = geo::quat_to_row(geo::matrix_to_quat(Rs.transpose() * ik.upper));
        Qk.row(fore) = geo::quat_to_row(geo::matrix_to_quat(ik.upper.transpose() * ik.lower));
        Qk.row(hand) = geo::quat_to_row(geo::matrix_to_quat(ik.lower.transpose() * Rhand));
      }
    }
  }

  // The free arms (Qb) blended into the solved ones (Qk) by the contact weight.
  Eigen::MatrixX4d blended(const Frame& f, double time, const Eigen::MatrixX4d& Qb, const Eigen::MatrixX4d& Qk) const {
    const double w = clip_kind_has_contact(p_.kind) ? contact_weight(p_, time) : 0;
    Eigen::MatrixX4d Q = Qb;
    for (int h = 0; h < 2; ++h) {
      if (!f.goal[h].active) continue;
      for (int j = kHand[h] - 2; j <= kHand[h]; ++j)
        Q.row(j) = geo::quat_to_row(
            geo::slerp(geo::quat_from_row(Qb.row(j).transpose()), geo::quat_from_row(Qk.row(j).transpose()), w));
    }
    return Q;
  }

  // The contacts of frame t on its final pose: their errors, and the intervals they open or close.
  void measure_contacts(int t, const Frame& f) {
    for (int h = 0; h < 2; ++h) {
      if (f.goal[h].contact && clip_.targets_found) {
        const double e =
            f.goal[h].on_other_palm ? (f.palm_pos[0] - f.palm_pos[1]).norm() : (f.palm_pos[h] - f.target[h]).norm();
        clip_.contact_error(t, h) = e;
        clip_.max_contact_error = std::max(clip_.max_contact_error, e);
        if (open_[h].first < 0) {
          open_[h].first = t;
          open_[h].s = f.goal[h].on_other_palm ? palm_point(kHand[1 - h]) : f.goal[h].point;
        }
      } else {
        close_interval(h, t - 1);
      }
    }
  }

  void close_interval(int h, int last) {
    if (open_[h].first < 0) return;
    ContactInterval ci;
    ci.hand = kHand[h];
    ci.target = open_[h].s;
    char buf[160];
    const char* hand = h ? "right" : "left";
    if (p_.kind == ClipKind::Clap)
      std::snprintf(buf, sizeof buf, "%s palm on the %s palm", hand, h ? "left" : "right");
    else
      std::snprintf(buf, sizeof buf, "%s palm on %s (l %.2f, phi %.2f)", hand,
                    geo::mixamo_joint_names()[size_t(open_[h].s.bone)].c_str(), open_[h].s.l, open_[h].s.phi);
    ci.description = buf;
    ci.moving = p_.kind == ClipKind::ScratchHead;
    ci.first = open_[h].first;
    ci.last = last;
    clip_.contacts.push_back(ci);
    open_[h].first = -1;
  }

  const AnchorRig& rig_;
  const geo::Character& c_;
  const Program p_;
  Clip clip_;
  SurfaceAnchor palm_[2];
  double upper_[2], lower_[2], arm_length_;
  Vector3d rest_dir_[2];
  std::vector<CachedAnchor> cache_;
  Interval open_[2];
  geo::Matrix3dList R_;
  Eigen::MatrixX3d P_;
};

}  // namespace

Clip perform_clip(const ClipSpec& spec, const AnchorRig& rig) { return ClipPerformer(spec, rig).perform(); }

}  // namespace synth
