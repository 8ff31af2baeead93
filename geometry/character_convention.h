// Bring a character read from a general file (OBJ, glTF) into the project's rest convention:
// Y up, facing +Z (+X is the character's left), centimetres, lowest vertex at y = 0 and the
// Hips joint at x = z = 0. R2ET npz files are already in it and are not passed through here.
//
// Up is taken from Hips -> Head, across from RightArm -> LeftArm, each snapped to the nearest
// coordinate axis; when those are not +Y and +X, the character is rotated (a warning says by
// how much). Snapping keeps a character's own lean: a real one's head is forward of its hips.
// A mesh whose height is below meters_below (units) is taken to be in metres and scaled by 100
// (with a warning), unless unit_scale is given.
#pragma once

#include "geometry/character.h"

#include <string>
#include <vector>

namespace geo {

struct ConventionOptions {
  double unit_scale = 0.0;    // 0: automatic (metres -> cm when the mesh is shorter than meters_below)
  double meters_below = 10.0;
  bool warn_if_not_t_pose = true;  // arms more than 20 degrees off horizontal
};

// Needs c.V and c.skeleton (22 joints); c.W may be empty. Appends warnings prefixed with source.
// The rotation (rows: the convention's axes in the file's coordinates) from rest joint positions
// (22 x 3); the identity when the directions are degenerate. motion_gltf uses it for animations.
Eigen::Matrix3d convention_rotation(const Eigen::MatrixX3d& rest_joints);

void to_rest_convention(Character& c, const ConventionOptions& options, std::vector<std::string>& warnings);

}  // namespace geo
