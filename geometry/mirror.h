// Left-right mirroring of a clip on the 22-joint skeleton, the training augmentation of
// `meshret train` (docs/DESIGN.md leaves augmentation open; this is the one the project uses).
//
// The mirror is the reflection x -> -x, the character's left-right plane in the Mixamo
// convention (Y up, facing +Z; docs/DESIGN.md section 3). A rotation R becomes M R M with
// M = diag(-1, 1, 1), which for a quaternion (w, x, y, z) is (w, x, -y, -z); every Left* joint
// takes the mirrored rotation of its Right* twin and back, the spine, neck and head keep their
// own. Played on a left-right symmetric skeleton, the mirrored clip's world joint positions are
// the original's reflected, with the sides swapped: a right hand on the left hip becomes a left
// hand on the right hip. On a slightly asymmetric body it is still a plausible motion of that
// body, which is all an augmentation needs.
//
// Legend: T frames.   Q: T*22 x 4 (w, x, y, z),   root: T x 3.
#pragma once

#include <array>

#include "geometry/mixamo_clip.h"

namespace geo {

// For each of the 22 joints, its mirror twin (itself for the spine chain).
const std::array<int, kMixamoJoints>& mixamo_mirror_joints();

// The mirrored clip: rotations and root reflected and left/right swapped, skeleton offsets
// reflected and swapped the same way, the frame time kept. Mirroring twice gives the clip back.
MixamoClip mirror_left_right(const MixamoClip& clip);

}  // namespace geo
