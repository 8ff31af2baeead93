// glTF 2.0 skinned meshes (.gltf or .glb, through Debian's libtinygltf) -> Character.
//
// Takes the first skin that a mesh node uses, and every mesh node skinned by it (primitives in
// TRIANGLES mode; POSITION, JOINTS_n and WEIGHTS_n sets). The skin's joint nodes are matched to
// the 22 joints by name (through the joint map, else after strip_joint_prefix); weights on other joints (fingers, head
// tops, twist bones) are moved to their nearest ancestor among the 22. The rest pose is the bind
// pose: joint j sits at the translation of inverse(inverseBindMatrix_j), in the mesh's space,
// where the unskinned POSITIONs also live (glTF ignores a skinned mesh node's own transform).
// Without inverse bind matrices the joints' global node transforms are used (with a warning).
// Then to_rest_convention (metres -> cm, axes) and finalize_character.
#pragma once

#include "geometry/character.h"
#include "formats/character_convention.h"
#include "formats/joint_map.h"

#include <string>
#include <vector>

namespace geo {

struct GltfCharacterOptions {
  ConventionOptions convention;
  CharacterCheckOptions check;
  JointNameMap joint_map;  // node name -> one of the 22 (joint_map.h); empty: Mixamo names
};

CharacterLoadResult load_character_gltf(const std::string& path, const GltfCharacterOptions& options = {});
// The names of the file's nodes (for the joint-map guesser); an error naming the file, if any.
std::string gltf_node_names(const std::string& path, std::vector<std::string>& names);
// The same from the file's bytes in memory; `path` names the file in messages, and its folder is
// where external buffers ("uri": "NAME.bin") are looked for.
CharacterLoadResult load_character_gltf_bytes(const std::string& bytes, const std::string& path,
                                              const GltfCharacterOptions& options = {});

}  // namespace geo
