#pragma once
// The evaluation metrics (DESIGN.md section 5) and the Copy baseline.
//
// Legend: T frames, J = 22 joints, S sensors. Joint positions P are T*J x 3 (row t*J + j), as
// geometry/forward_kinematics.h gives them.

#include <array>

#include "autograd/tensor.h"
#include "geometry/character.h"
#include "geometry/mixamo_reduction.h"
#include "meshret/dmi.h"

namespace meshret {

// Mean over frames, joints and axes of (P_pred - P_true)^2 / h^2 (the squared distance over the
// squared target height, as SAN's evaluation; the paper writes 1/h).
double mse_global(const Eigen::MatrixX3d& P_pred, const Eigen::MatrixX3d& P_true, double height, int joints = 22);
// The same with every frame's joints taken relative to its root joint (joint 0).
double mse_local(const Eigen::MatrixX3d& P_pred, const Eigen::MatrixX3d& P_true, double height, int joints = 22);

// Contact error over the arm groups' selected pairs (groups left_arm and right_arm: an arm
// sensor against the torso, the head or the other arm) that are valid on both characters and
// whose source distance |d_A| is below 2 R_A: the mean of max(0, |d_B| / norm_B - |d_A| / norm_A)^2
// (zero where the target is at least as close as the source). With norm = the arm radii R this
// is the paper's number; with norm = the heights, the height-normalised variant eval also prints.
// d_source, d_target: per group [N, K, P, 3] pair vectors; pairs: M_tgt.
struct ContactError {
  double value = 0;
  int64_t pairs = 0;  // how many pairs were in contact range
};
ContactError contact_error(const std::array<ag::Tensor<double>, kGroups>& d_source,
                           const std::array<ag::Tensor<double>, kGroups>& d_target, const DmiPairs& pairs,
                           double arm_radius_source, double norm_source, double norm_target);

// Penetration: per frame, the share of arm vertices (dominant segment in the arms) whose
// generalised winding number with respect to the posed torso segment meshes exceeds 0.5; the
// mean over frames, in percent. Q: T*J x 4 local rotations, root T x 3, on the character.
double penetration_percent(const geo::Character& c, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root);

// The Copy baseline: the source's local rotations unchanged, the root translation scaled by the
// ratio of the hip heights.
geo::MixamoClip copy_retarget(const geo::MixamoClip& source, const geo::Character& source_character,
                              const geo::Character& target_character);

}  // namespace meshret
