// Seeded clips (30 fps, 2 to 10 s) for a synthetic character, with real contacts.
//
// A clip is a program: its kind and a seed fix every random choice (timing, amplitudes, where
// on the body a hand goes, as semantic points of synth/surface_anchor.h, with lengths as
// fractions of the performer's own limbs and height). Performing the program on a character
// gives that character's motion; the contacts are solved on that character's own surface with
// analytic two-bone IK (the palm point of each hand, itself a semantic point on the hand, is
// placed on the posed target point, 0.2 cm out along its normal). Performing the same program on
// another character B gives the contact-preserving ground truth for retargeting a clip onto B:
// the same rotations wherever the program sets rotations (torso, legs, head, free arms), the
// root scaled by B's hip height, and the contacts solved on B's surface at the same semantic
// places. Free arms hang no lower than the performer's torso allows (see max_arm_down_angle), so
// a clip whose program hangs the arms close to a thin body lifts them clear of a fat one.
//
// Legend: T frames, J = 22 joints.
//   Q     T*J x 4  local joint rotations (w, x, y, z), row t*J + j
//   root  T x 3    world Hips position
#pragma once

#include "synth/surface_anchor.h"

#include <cstdint>
#include <string>
#include <vector>

namespace synth {

enum class ClipKind : int {
  Clap = 0, HandsOnHips, HandsOnBelly, HandsOnHead, ArmsCrossed, TouchForearm, ScratchHead,  // contact
  Wave, ArmSwing, WalkInPlace, IdleSway,                                                    // contact-free
};
constexpr int kClipKinds = 11;
const char* clip_kind_name(ClipKind k);
bool clip_kind_has_contact(ClipKind k);

struct ClipSpec {
  std::string name;      // file stem, e.g. "clap_003"
  ClipKind kind = ClipKind::IdleSway;
  uint64_t seed = 1;
  double duration = 4;   // seconds, 2 .. 10
  double fps = 30;
  int frames() const { return std::max(2, int(std::lround(duration * fps))); }
};
// Duration drawn in [2, 10] s from the seed.
ClipSpec random_clip_spec(uint64_t seed, ClipKind kind, const std::string& name);

// One hand's contact over an interval of frames (inclusive), all frames in between in full
// contact. `target` names the place on the body; for a clap the target is the other hand's palm.
struct ContactInterval {
  int hand = geo::LeftHand;  // LeftHand or RightHand
  SemanticPoint target;
  std::string description;   // e.g. "left palm on Spine (l 0.20, phi 4.90)"
  bool moving = false;       // scratching: the target moves around `target` during the hold
  int first = 0, last = 0;
};

struct Clip {
  ClipSpec spec;
  Eigen::MatrixX4d Q;
  Eigen::MatrixX3d root;
  std::vector<ContactInterval> contacts;
  // Per frame and hand (0 left, 1 right): distance in cm from the palm point to its contact
  // target where the hand is in full contact, -1 elsewhere.
  Eigen::MatrixX2d contact_error;
  double max_contact_error = 0;  // over all contact frames (0 without contacts)
  bool targets_found = true;     // every semantic target's ray hit the performer's body
  bool reached = true;           // every IK target was within reach
  int frames() const { return int(root.rows()); }
};

// The palm point of a hand (LeftHand or RightHand): the semantic point (hand, 0.5, palm side).
SemanticPoint palm_point(int hand);

// The lowest a free arm may hang below the horizontal on this character, radians: low enough to
// hang by the side of a thin body, high enough to clear the torso's widest point (plus the arm's
// radius) on a fat one.
double max_arm_down_angle(const geo::Character& c);

Clip perform_clip(const ClipSpec& spec, const AnchorRig& performer);

// The same clip with rotations copied as they are onto another character (plain skeletal
// retargeting, "Copy"): Q unchanged, root scaled by the ratio of hip heights.
Eigen::MatrixX3d scaled_root(const Eigen::MatrixX3d& root, const geo::Character& from, const geo::Character& to);

}  // namespace synth
