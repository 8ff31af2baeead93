// OBJ meshes (through tinyobjloader) -> Character.
//
// The skeleton comes from, in this order: options.skeleton, the joint lines of the weights
// file, or options.skeleton_bvh (a BVH reduced to the 22 joints; its OFFSETs, i.e. its rest
// pose). The weights come from options.weights_path (see weights_file.h for the format) or,
// when none is given, from distances to the bones (bone_weights.h, with a warning).
// Polygons are fan-triangulated. Then to_rest_convention and finalize_character.
#pragma once

#include "geometry/bone_weights.h"
#include "geometry/character.h"
#include "formats/character_convention.h"

#include <optional>
#include <string>

namespace geo {

struct ObjCharacterOptions {
  std::string weights_path;        // companion weights file; empty: derive from bone distances
  std::string skeleton_bvh;        // optional BVH giving the rest skeleton
  std::optional<Skeleton> skeleton;  // optional explicit 22-joint skeleton (file units)
  BoneWeightOptions bone_weights;
  ConventionOptions convention;
  CharacterCheckOptions check;
};

CharacterLoadResult load_character_obj(const std::string& path, const ObjCharacterOptions& options = {});

}  // namespace geo
