#pragma once
// `meshret retarget` over a library: every clip of a folder onto every one of several target
// characters, written as OUT_DIR/TARGET/CLIP.EXT on each target's own rig. A clip or a character
// that fails is reported with its reason and skipped while the rest go on. Beside every output
// a record (CLIP.EXT.meshret.json) keeps the settings and input files that made it and the clip's
// numbers, so that a rerun skips what is already written with the same settings and an
// interrupted batch resumes where it stopped. The summary (OUT_DIR/summary.csv and .json) lists
// every clip with its frames, time, penetration and contact against the source: numbers that
// need no ground truth. Under mpirun the clips are shared out over the ranks and rank 0 writes the
// one summary (train/distributed.h).

#include <iosfwd>
#include <string>
#include <vector>

#include "meshret/retarget.h"
#include "train/dataset.h"

namespace meshret::train {

// The motion files of a folder (load_clip's extensions, sorted by name), or the one file given.
std::vector<std::string> motion_files(const std::string& file_or_folder);

// The character files a --target value names: a folder's (.npz, .glb, .gltf, .obj, .fbx, sorted by
// name), or a comma-separated list of files.
std::vector<std::string> character_files(const std::string& list_or_folder);

struct BatchOptions {
  std::string out_dir;
  std::string extension = ".bvh";  // of every output: .bvh, .glb or .gltf
  RetargetOptions retarget;        // the model and the refinement, as for one clip
  // Everything besides the input files that decides an output (method, model, refinement and
  // reading flags), as text: an output recorded with other settings is redone.
  std::string settings;
  std::vector<std::string> inputs;  // files besides the clip and the target that decide it (source, model)
  bool progress = true;             // a progress bar over the whole batch, on stderr
};

struct BatchRow {
  std::string target, clip, output;
  std::string status;  // "retargeted", "up to date" (kept from an earlier run) or "failed"
  std::string reason;  // why it failed
  int64_t frames = 0;
  double seconds = 0;  // retargeting time, without loading and writing
  double penetration = 0, source_penetration = 0;  // % of arm vertices inside the torso
  double contact = 0;                              // the paper's contact error against the source
};

struct BatchReport {
  std::vector<BatchRow> rows;
  int retargeted = 0, up_to_date = 0, failed = 0;
};

// Retargets every clip onto every target (targets outer, clips inner), writes the outputs, their
// records and the summary. `log` gets one line per clip and the failures' reasons (at rank 0,
// which also gets every row; every rank gets the counts).
BatchReport retarget_batch(const PreparedCharacter& source, const geo::CharacterReadOptions& source_read,
                           const std::vector<std::string>& clips, const std::vector<std::string>& targets,
                           const geo::CharacterReadOptions& target_read, const BatchOptions& options,
                           std::ostream& log);

}  // namespace meshret::train
