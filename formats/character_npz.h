// R2ET shape files (.npz) -> Character.
//
// Reads rest_vertices (V x 3), rest_faces (F x 3), skinning_weights (V x 22), skeleton (22 x 3,
// parent-relative OFFSETs, row 0 the Hips OFFSET) and joint_names (22 strings, with or without a
// 'mixamorig:' prefix, any order: columns are reordered by name). R2ET vertices are relative to
// the rest Hips position; skeleton[0] is added so the feet stand on the floor (docs/DESIGN.md,
// "Reading real files").
#pragma once

#include "geometry/character.h"

#include <string>

namespace geo {

struct NpzCharacterOptions {
  bool vertices_relative_to_hips = true;  // R2ET convention: add skeleton[0] to the vertices
  CharacterCheckOptions check;
};

CharacterLoadResult load_character_npz(const std::string& path, const NpzCharacterOptions& options = {});
// The same from the file's bytes in memory (the fuzz target's way in); `path` names it in messages.
CharacterLoadResult load_character_npz_bytes(const std::string& bytes, const std::string& path,
                                             const NpzCharacterOptions& options = {});

}  // namespace geo
