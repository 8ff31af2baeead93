#pragma once
// A character re-proportioned for training (issue 26, "bodies the network has not seen"): its
// bone lengths and girth scaled per body region, the mesh deformed consistently with its skin.
//
// Each joint j's bone (j to its main child; for a leaf, its parent to j) gets a length scale s_j
// and a girth scale g_j. The skeleton's offsets are scaled by the scale of the bone they end, and
// every vertex v moves as linear blend skinning would carry it, with each joint's rest frame
// stretched: v' = sum_j w_j (x'_j + S_j (v - x_j)), where x_j, x'_j are the old and new rest joint
// positions and S_j = s_j d_j d_j^T + g_j (I - d_j d_j^T) along the bone's direction d_j. Then the
// character is moved so that its lowest vertex stays at the old floor height. A uniform scale k
// of every length and girth scales the whole mesh by k about the root's floor point.

#include <array>
#include <string>

#include "geometry/character.h"

namespace geo {

struct Proportions {
  double torso = 1;        // length of Hips -> Spine -> Spine1 -> Spine2 -> Neck
  double neck = 1;         // Neck -> Head
  double shoulders = 1;    // Spine2 -> the shoulders and LeftShoulder -> LeftArm (width)
  double arms = 1;         // upper arms and forearms (LeftArm -> LeftForeArm -> LeftHand)
  double legs = 1;         // thighs and shins (LeftUpLeg -> LeftLeg -> LeftFoot), and the hips' width
  double torso_girth = 1;  // perpendicular to the spine (Hips, Spine, Spine1, Spine2)
  double limb_girth = 1;   // perpendicular to the arm and leg bones
  double head = 1;         // the head in every direction, and the neck's girth
  double hands = 1;        // the hands in every direction
  double feet = 1;         // the feet and toes in every direction
  // Every field, in this order, for messages and random draws.
  std::array<double*, 10> values() {
    return {&torso, &neck, &shoulders, &arms, &legs, &torso_girth, &limb_girth, &head, &hands, &feet};
  }
};

// Random proportions around the character's own: each length and girth scale drawn uniformly
// within 1 +- spread (girths within 1 +- 2 spread, since bodies differ more in girth than in bone
// length), the left and right sides alike. `u` gives uniform numbers in [0, 1).
template <typename Uniform>
Proportions random_proportions(Uniform&& u, double spread) {
  Proportions p;
  for (double* v : p.values()) *v = 1 + spread * (2 * u() - 1);
  p.torso_girth = 1 + 2 * spread * (2 * u() - 1);
  p.limb_girth = 1 + 2 * spread * (2 * u() - 1);
  return p;
}

// The re-proportioned copy (finalize_character run on it; name gets `suffix`). Throws
// std::invalid_argument on a non-positive scale, naming the field.
Character reproportion(const Character& c, const Proportions& p, const std::string& suffix);

}  // namespace geo
