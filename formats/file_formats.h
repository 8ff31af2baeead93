#pragma once
// Which reader or writer a character or motion file goes through, by its extension: the one place
// that decides. Everything above (retargeting, the dataset, the commands) names a file and gets a
// character or a clip on the 22 joints back, or an error that names the file.
//
//   characters  .npz (R2ET shape files), .glb/.gltf, .fbx/.dae (through assimp), .obj (with
//               NAME.weights beside it when there is one)
//   motions     .bvh, .fbx/.dae (reduced to the 22 joints), the animation of a skinned .glb/.gltf
//   output      .bvh (the clip on its skeleton), .glb/.gltf (the character playing the clip)

#include <string>
#include <vector>

#include "geometry/character.h"
#include "formats/character_convention.h"
#include "formats/joint_map.h"
#include "geometry/mixamo_clip.h"

namespace geo {

// Formats are told apart by files::lower_extension (files/extension.h): ".FBX" is ".fbx".
// True for the extensions read_character_file reads.
bool is_character_file(const std::string& path);
// True for the extensions read_clip_file reads.
bool is_motion_file(const std::string& path);

// How to read a character file that is not in the Mixamo conventions (the --joint-map, --units,
// --up and --forward flags); the defaults read Mixamo-like files.
struct CharacterReadOptions {
  JointNameMap joint_map;        // glTF and FBX (npz and OBJ files carry the 22 names)
  ConventionOptions convention;  // glTF, FBX and OBJ
};

// A character file read by its extension, with the loader's warnings; an unknown extension is an
// error that names the file.
CharacterLoadResult read_character_file(const std::string& path, const CharacterReadOptions& options = {});

struct ClipReadResult {
  MixamoClip clip;
  std::vector<std::string> warnings;
  std::string error;
  bool ok() const { return error.empty(); }
};

// A motion file read by its extension, its joints through the joint map (empty: Mixamo names,
// else a guessed convention). A clip on an A-posed rig is re-expressed from the T-pose, with a
// warning, since the method's characters stand in the T-pose.
ClipReadResult read_clip_file(const std::string& path, const JointNameMap& joint_map = {});

// Writes `clip` by the extension of `path`: .bvh, or .glb/.gltf with `target`'s mesh and skin
// playing it. Returns an error naming the file, or "".
std::string write_clip_file(const std::string& path, const Character& target, const MixamoClip& clip);

// The joint (node) names of a motion or character file with a skeleton (.bvh, .fbx/.dae,
// .glb/.gltf), for guessing a joint map. Returns an error, or "".
std::string file_joint_names(const std::string& path, std::vector<std::string>& names);

}  // namespace geo
