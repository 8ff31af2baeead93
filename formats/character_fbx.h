// FBX skinned characters (and the other formats assimp reads: DAE, ...) -> Character, through
// Debian's libassimp (see assimp_scene.h for the import settings and why).
//
// Every mesh with bones is taken (meshes without bones are left out, with a warning). Joints are
// the scene's nodes matched to the 22 by name (joint_map.h: the name map, else the name after
// strip_joint_prefix); when that leaves joints unmatched and no map was given, the guessed map of
// a known convention is used (with a warning naming it). Weights of other bones (fingers, twist
// and helper bones) move to their nearest ancestor among the 22.
//
// Rest pose: the bind pose. A bone's bind transform in the world is G_mesh * inverse(offset),
// with G_mesh the global transform of the mesh's node (assimp's offset matrix maps mesh space to
// bone space at bind time); the rest vertices are G_mesh * v. One of the 22 without a bone (no
// weights, so no cluster) is placed from its node relative to the nearest node that has one.
// Vertices come out of assimp once per face corner; corners of one control point (same
// position, same weights) are welded back together.
//
// Units and axes: the file's UnitScaleFactor (cm per unit) and UpAxis/CoordAxis are applied
// first, unless the options override them; then to_rest_convention (which checks the axes
// against the skeleton) and finalize_character.
#pragma once

#include "geometry/character.h"
#include "formats/character_convention.h"
#include "formats/joint_map.h"

#include <string>

namespace geo {

struct FbxCharacterOptions {
  ConventionOptions convention;  // unit_scale > 0 or forward/up set: the file's own are ignored
  CharacterCheckOptions check;
  JointNameMap joint_map;  // empty: Mixamo names, else a guessed convention
};

CharacterLoadResult load_character_fbx(const std::string& path, const FbxCharacterOptions& options = {});
// The same from the file's bytes in memory; `path` names it in messages (and its extension the format).
CharacterLoadResult load_character_fbx_bytes(const std::string& bytes, const std::string& path,
                                             const FbxCharacterOptions& options = {});

// The names of the file's nodes (for the joint-map guesser); an error naming the file, if any.
std::string fbx_node_names(const std::string& path, std::vector<std::string>& names);

}  // namespace geo
