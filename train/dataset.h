#pragma once
// The data pipeline: a dataset folder loaded once, with everything the trainer, retargeting and
// evaluation need per character (sensors, rig, geometry features) and per clip (22 joints,
// 30 fps, 6-D rotations).
//
// Layout (the synthetic datasets of `meshret synth` and ../shared/data/mixamo both fit):
//   DIR/characters/[any/sub/folders/]NAME.{npz,glb,gltf,obj,fbx}   (OBJ: NAME.weights beside it)
//   DIR/motions/CHARACTER/CLIP.{bvh,fbx}                            the clips, by performer
//   DIR/ground_truth/SOURCE__TARGET/CLIP.bvh                    optional: CLIP retargeted to TARGET
//   DIR/manifest.json                                           optional: "split" of characters/clips
// A character or clip that cannot be used is skipped with the reason in `skipped`.

#include <iosfwd>
#include <string>
#include <vector>

#include "formats/file_formats.h"
#include "geometry/mixamo_clip.h"
#include "meshret/prepared_character.h"
#include "train/split.h"

namespace meshret::data {

struct ClipData {
  std::string name, file;
  int character = -1;    // the performer, an index into Dataset::characters
  geo::MixamoClip clip;  // 22 joints at 30 fps, on the file's own offsets
  Tensor<float> q6;      // [T, 22, 6] local rotations
};

struct Dataset {
  std::string dir;
  std::vector<PreparedCharacter> characters;
  std::vector<ClipData> clips;
  std::vector<std::string> skipped;  // "file: reason"
  Split split;                       // from manifest.json when present
  int find_character(const std::string& name) const;
};

struct LoadOptions {
  int min_frames = 8;  // shorter clips are skipped
  double fps = 30;
  std::string split_file;  // a JSON file with a "split" object (as in manifest.json); overrides it
  geo::CharacterReadOptions read;  // every character file; its joint map also for the clips
};

// Loads and checks every character and clip; fails only when nothing usable is left.
Dataset load_dataset(const std::string& dir, const LoadOptions& options = {}, std::ostream* log = nullptr);

// A character file (geo::read_character_file), checked for use (no partial mesh, a valid arm
// sensor), with its sensors and rig.
PreparedCharacter load_character(const std::string& path, const geo::CharacterReadOptions& options = {});

// The dataset with `copies` re-proportioned versions of each training character added as training
// characters (geometry/reproportion.h; named NAME~1, NAME~2, ...), their proportions drawn from
// `seed` within geo::random_proportions(spread). They have no clips: they are targets only. A
// copy that cannot be used is left out and said on `log`.
Dataset with_reproportioned(const Dataset& d, int copies, double spread, uint64_t seed, std::ostream& log);

}  // namespace meshret::data
