// Bring a character read from a general file (OBJ, glTF, FBX) into the project's rest
// convention: Y up, facing +Z (+X is the character's left), centimetres, lowest vertex at y = 0
// and the Hips joint at x = z = 0. R2ET npz files are already in it and are not passed through.
//
// Up is taken from Hips -> Head, across from RightArm -> LeftArm (so the facing is
// across x up), each snapped to the nearest coordinate axis; when those are not +Y and +X, the
// character is rotated (a warning says by how much). Snapping keeps a character's own lean: a
// real one's head is forward of its hips. `up` and `forward` override them: axes of the file's
// coordinates ("+Y", "-Z", ...), the one not given still found from the skeleton. A mesh whose
// height is below meters_below (units) is taken to be in metres and scaled by 100 (with a
// warning), unless unit_scale (cm per file unit) is given.
#pragma once

#include "geometry/character.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace geo {

struct ConventionOptions {
  double unit_scale = 0.0;    // cm per unit; 0: automatic (metres -> cm when shorter than meters_below)
  double meters_below = 10.0;
  // The format's own unit is the metre (glTF): metres are then found without a warning, and a
  // file that is in cm by its height gets one instead.
  bool format_in_metres = false;
  bool warn_if_not_t_pose = true;  // arms more than 20 degrees off horizontal (when not converted)
  bool t_pose = true;  // the loaders convert A-poses into the T-pose (to_t_pose, character.h)
  std::string up, forward;         // "+X" .. "-Z" in the file's coordinates; empty: from the skeleton
};

// "+X", "-z", "Y" -> a unit axis; false when `text` names none.
bool parse_axis(const std::string& text, Eigen::Vector3d& axis);
// "cm", "m", "mm", "in", "ft" or a number (cm per unit) -> cm per unit; false when neither.
bool parse_units(const std::string& text, double& cm_per_unit);

// The rotation into the convention (rows: its axes in the file's coordinates) from an up and an
// across (left) direction, each snapped to the nearest coordinate axis; the identity when they
// are degenerate. The second form takes them from rest joint positions (22 x 3), as motion_gltf
// does for animations.
Eigen::Matrix3d convention_rotation(const Eigen::Vector3d& up, const Eigen::Vector3d& across);
Eigen::Matrix3d convention_rotation(const Eigen::MatrixX3d& rest_joints);

// Needs c.V and c.skeleton (22 joints); c.W may be empty. Appends warnings prefixed with source
// and sets c.assumed (what was taken for up, facing and units, and from where).
void to_rest_convention(Character& c, const ConventionOptions& options, std::vector<std::string>& warnings);

}  // namespace geo
