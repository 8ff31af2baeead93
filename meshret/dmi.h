#pragma once
// The dense mesh interaction (DMI) field (docs/DESIGN.md sections 1 and 5).
//
// For observation sensor i and target sensor j in a frame, d = t_i^-1 (p_j - p_i): where j sits
// in i's tangent frame. The field is kept only between interacting parts, in the six groups of
// the authors' released code (docs/DESIGN.md section 6): each whole arm observing the head; each
// forearm + hand observing the other arm and the torso; each shin observing the other leg and
// the torso. The upper arms and thighs do not observe the torso: their pairs with it sit at the
// armpit and groin, where directions come from body shape rather than pose, and they dominated
// the field. Per observation sensor and target part only the L/2 nearest and the L/2 furthest
// valid target sensors in the source frame are kept. The same index pairs are then read on any
// character.
//
// Legend: N frames (batch x time), S sensors, K observation sensors of a group, P pairs per
// observation sensor (targets x L).

#include <array>
#include <string>
#include <vector>

#include "meshret/posing.h"

namespace meshret {

inline constexpr int kGroups = 6;

struct InteractionGroup {
  std::string name;            // left_arm_head, right_arm_head, left_forearm, right_forearm, left_shin, right_shin
  std::vector<int> observers;  // the sensor bones (joints) whose sensors observe
  std::vector<geo::BodyPart> targets;
  geo::BodyPart side;  // the limb the observers belong to (its limb diameter normalises contact)
};
const std::array<InteractionGroup, kGroups>& interaction_groups();
// The groups the paper's contact metric reads: each forearm + hand against the other arm and the torso.
inline constexpr std::array<int, 2> kForearmGroups{2, 3};

// Which sensors (indices into the coordinate list) observe and are observed in each group; the
// same for every character with the same coordinates.
struct DmiLayout {
  std::array<std::vector<int64_t>, kGroups> observers;                 // K_g sensors
  std::array<std::vector<std::vector<int64_t>>, kGroups> target_sets;  // per target part, its sensors
  int L = 20;
  int64_t pairs_per_observer(int g) const { return int64_t(target_sets[g].size()) * L; }
};
DmiLayout make_dmi_layout(const std::vector<SensorCoord>& coords, int L = 20);

// The selected pairs of one group over N frames, row-major [N, K, P].
struct GroupPairs {
  int64_t N = 0, K = 0, P = 0;
  std::vector<int64_t> i, j;   // sensor indices
  std::vector<uint8_t> valid;  // the mask M: 1 where the pair counts
};
struct DmiPairs {
  std::array<GroupPairs, kGroups> groups;
  int64_t valid_count() const;
};

// Selects the pairs on the source: p [N, S, 3] posed source sensors, valid_source S. A pair is
// valid when both sensors are valid; where a part has fewer than L valid sensors the rest are
// padding (invalid, pointing at the observer itself).
template <typename Real>
DmiPairs select_pairs(const Tensor<Real>& p, const std::vector<uint8_t>& valid_source, const DmiLayout& layout);

// M_tgt: the same pairs with those touching a sensor invalid on the target dropped.
DmiPairs restrict_to_target(const DmiPairs& source, const std::vector<uint8_t>& valid_target);

// d = t_i^-1 (p_j - p_i) for every pair of a group on posed sensors ([N, S, 3] and
// [N, S, 3, 3]): [N, K, P, 3]. Differentiable in the posed sensors.
template <typename Real>
Tensor<Real> pair_vectors(const PosedSensors<Real>& posed, const GroupPairs& pairs);
// The same for a list of M pairs given as flat indices n * S + sensor: [M, 3].
template <typename Real>
Tensor<Real> pair_vectors_at(const PosedSensors<Real>& posed, const std::vector<int64_t>& flat_i,
                             const std::vector<int64_t>& flat_j);

}  // namespace meshret
