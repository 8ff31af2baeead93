// A character and an animation of it as glTF 2.0: a .glb (binary) or .gltf (JSON with the buffer
// embedded as a data URI), chosen by the extension, written atomically (geometry/atomic_file.h).
//
// What the file holds, in glTF's conventions (metres, Y up, the character facing +Z, which are
// the project's rest convention scaled from centimetres):
// - one node per joint of the 22, named as the skeleton names them, with the rest offsets as
//   translations and the hierarchy of docs/DESIGN.md; the Hips node is a root of the scene;
// - one mesh node with the rest mesh (POSITION with min/max, NORMAL, indices) skinned by a skin
//   over the 22 joints (inverse bind matrices of the rest joints). Every non-zero weight is kept:
//   as many JOINTS_n/WEIGHTS_n sets of four as the vertex with the most influences needs;
// - with a clip, one animation: a rotation channel per joint and a translation channel on the
//   Hips (the clip's root), LINEAR, at the clip's frame times. Quaternion signs are kept
//   continuous from frame to frame, so that interpolation takes the short way.
#pragma once

#include <string>

#include "geometry/character.h"
#include "geometry/mixamo_clip.h"

namespace geo {

struct GltfWriteOptions {
  std::string animation_name = "retargeted";
};

// clip may be null (the character alone); its skeleton must be the 22 joints. Returns "" or an
// error naming the file.
std::string write_gltf(const std::string& path, const Character& character, const MixamoClip* clip,
                       const GltfWriteOptions& options = {});

}  // namespace geo
