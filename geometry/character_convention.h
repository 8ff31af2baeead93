// Bring a character read from a general file (OBJ, glTF) into the project's rest convention:
// Y up, facing +Z (+X is the character's left), centimetres, lowest vertex at y = 0 and the
// Hips joint at x = z = 0. R2ET npz files are already in it and are not passed through here.
//
// Up is taken from Hips -> Head, across from RightArm -> LeftArm; when these are more than
// axis_tolerance_deg off +Y and +X, the character is rotated (a warning says by how much).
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
  double axis_tolerance_deg = 1.0;
  bool warn_if_not_t_pose = true;  // arms more than 20 degrees off horizontal
};

// Needs c.V and c.skeleton (22 joints); c.W may be empty. Appends warnings prefixed with source.
void to_rest_convention(Character& c, const ConventionOptions& options, std::vector<std::string>& warnings);

}  // namespace geo
