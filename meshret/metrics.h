#pragma once
// The evaluation metrics (docs/DESIGN.md section 5) and the Copy baseline.
//
// Legend: T frames, J = 22 joints, S sensors. Joint positions P are T*J x 3 (row t*J + j), as
// geometry/forward_kinematics.h gives them.

#include <array>
#include <vector>

#include "autograd/tensor.h"
#include "geometry/character.h"
#include "geometry/mixamo_clip.h"
#include "meshret/dmi.h"

namespace meshret {

// Mean over frames, joints and axes of (P_pred - P_true)^2 / h^2 (the squared distance over the
// squared target height, as SAN's evaluation; the paper writes 1/h).
double mse_global(const Eigen::MatrixX3d& P_pred, const Eigen::MatrixX3d& P_true, double height, int joints = geo::kMixamoJoints);
// The same with every frame's joints taken relative to its root joint (joint 0).
double mse_local(const Eigen::MatrixX3d& P_pred, const Eigen::MatrixX3d& P_true, double height, int joints = geo::kMixamoJoints);

// "contact 2R", the project's first contact error (docs/DESIGN.md section 5): over the arm groups'
// selected pairs (an arm sensor against the head; a forearm or hand sensor against the other arm
// or the torso) that are valid on both characters and whose source distance |d_A| is below
// 2 R_A: the mean of max(0, |d_B| / norm_B - |d_A| / norm_A)^2 (zero where the target is at least
// as close as the source). norm = the arm radii R, or the heights for the height-normalised
// variant. d_source, d_target: per group [N, K, P, 3] pair vectors; pairs: M_tgt.
struct ContactError {
  double value = 0;
  int64_t pairs = 0;  // how many pairs were in contact range
};
ContactError contact_error(const std::array<ag::Tensor<double>, kGroups>& d_source,
                           const std::array<ag::Tensor<double>, kGroups>& d_target, const DmiPairs& pairs,
                           double arm_radius_source, double norm_source, double norm_target);

// The paper's contact metric as the authors' released evaluation computes it (docs/DESIGN.md
// section 6, RetNet.contact_precision). In each forearm group (forearm + hand against the other
// arm and the torso), over the pairs valid on both characters whose source distance is below
// 0.1 D_A (D the limb diameter of the observer's side, SensorSet::limb_diameter): the mean of
// (max(0, |d_B| - |d_A| h_B / h_A) / D_B)^2, i.e. both distances height-normalised and then
// divided by the target's diameter; a group without close pairs counts 0. The value is the mean
// of the two groups. Close pairs are rare (a few to a few hundred per clip), so call it on whole
// clips, not per window.
struct PaperContactError {
  double value = 0;
  std::array<double, 2> per_group{};  // left_forearm, right_forearm
  int64_t pairs = 0;                  // close pairs, both groups
};
PaperContactError paper_contact_error(const std::array<ag::Tensor<double>, kGroups>& d_source,
                                      const std::array<ag::Tensor<double>, kGroups>& d_target, const DmiPairs& pairs,
                                      const SensorSet& sensors_source, const SensorSet& sensors_target,
                                      double height_source, double height_target);

// Penetration: per frame, the share of arm vertices (dominant segment in the arms) whose
// generalised winding number with respect to the posed torso segment meshes exceeds 0.5; the
// mean over frames, in percent. Q: T*J x 4 local rotations, root T x 3, on the character.
double penetration_percent(const geo::Character& c, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root);
// The same per frame (T values in percent; penetration_percent is their mean).
std::vector<double> penetration_per_frame(const geo::Character& c, const Eigen::MatrixX4d& Q,
                                          const Eigen::MatrixX3d& root);
// The arm vertices (indices into c.V) that the same test finds inside the torso at one frame,
// for pictures that mark them: exactly the ones penetration_per_frame counts there (the same
// tree, built on frame 0 and refitted, so even the fast winding number's approximation agrees).
std::vector<int> penetrating_arm_vertices(const geo::Character& c, const Eigen::MatrixX4d& Q,
                                          const Eigen::MatrixX3d& root, int frame);

// The Copy baseline: the source's local rotations unchanged, the root translation scaled by the
// ratio of the hip heights.
geo::MixamoClip copy_retarget(const geo::MixamoClip& source, const geo::Character& source_character,
                              const geo::Character& target_character);

}  // namespace meshret
