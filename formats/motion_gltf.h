// The animation of a skinned glTF 2.0 file (.glb or .gltf) as a clip on the 22 joints, in the
// frame the glTF character loader puts the same file's character in (character_gltf.h).
//
// Method: the skin's joints are matched to the 22 by name (gltf_scene.h). Every channel of the
// chosen animation is sampled at evenly spaced frames (as many as the channel with the most
// keys has, over the animation's time range): LINEAR by lerp and slerp, STEP as it says,
// CUBICSPLINE through its values (its tangents are ignored, with a warning). Per frame the
// nodes' global transforms give each joint's skinning transform D = G * inverse(bind); its
// rotation is the joint's world rotation relative to the bind pose, its translation column
// applied to the bind position is the joint's world position. Those are then put into the
// project's rest convention the way to_rest_convention does it for the character (up from
// Hips->Head and left from the arms in the bind pose, snapped to the axes, metres scaled to centimetres when the bind
// skeleton is under 10 units tall), and turned into local rotations and a root path.
#pragma once

#include <string>
#include <vector>

#include "formats/joint_map.h"
#include "geometry/mixamo_clip.h"

namespace geo {

struct GltfMotionOptions {
  int animation = 0;    // which of the file's animations
  JointNameMap joint_map;  // the skin's joint names -> the 22 (joint_map.h); empty: Mixamo names
};

struct GltfMotionResult {
  MixamoClip clip;
  // Largest distance (cm) between the joints' sampled world positions and the clip's forward
  // kinematics: non-zero when extra joints between two of the 22 move, or bones are scaled.
  double max_position_error = 0;
  std::string error;
  std::vector<std::string> warnings;
  bool ok() const { return error.empty(); }
};

GltfMotionResult load_motion_gltf(const std::string& path, const GltfMotionOptions& options = {});
// The same from the file's bytes in memory; `path` names the file in messages.
GltfMotionResult load_motion_gltf_bytes(const std::string& bytes, const std::string& path,
                                        const GltfMotionOptions& options = {});

}  // namespace geo
