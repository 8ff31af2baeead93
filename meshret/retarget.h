#pragma once
// Retargeting a whole clip of any length: Copy, the trained model, and either followed by the
// geometry-aware refinement (meshret/refine.h). The clip is resampled to 30 fps and cut into
// windows of T frames with a hop of T/2; the windows' 6-D results are blended with triangular
// weights (so there are no seams), turned back into rotations, and resampled to the input's frame
// time. The target's root is the source's scaled by the hip heights.

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "meshret/model.h"
#include "meshret/prepared_character.h"
#include "meshret/refine.h"

namespace meshret {

// Told after every refinement window: frames done, of total, and a note ("3/12 windows"); the
// last call has done == total. The command line draws a progress bar with it.
using RetargetProgress = std::function<void(int64_t done, int64_t total, const std::string& note)>;

struct RetargetOptions {
  MeshRetModel<float>* model = nullptr;  // null: start from Copy
  // The model's guard: each of its windows is moved toward Copy's until its root-relative MSE
  // against Copy (meshret::local_shift, in squared target heights) is at most this; 0: off.
  // On a body far from the training characters the network's output drifts (recipe 3 at 2,000
  // steps: 3x Copy's root-relative MSE onto the unseen Ortiz, docs/QUALITY.md), and no ground
  // truth says so at retarget time; the shift from Copy is what can be measured. The default is
  // the mean shift of the default refinement on the validation split (training characters only,
  // tools/validation_sweep.sh: 8.56e-5 over its 36 triples): the model may move as far from Copy
  // as the refinement does.
  double model_shift_cap = 8.6e-5;
  int refine = 0;                        // refinement iterations per window (0: none)
  RefineOptions refine_options;          // its weights and settings (iterations are `refine`)
  int window = 30;                       // frames per refinement window (the model uses its own)
  // The penetration guard: a refined window whose penetration metric exceeds p, the larger of its
  // start's and Copy's, by
  // more than guard_tolerance + guard_relative x p (percentage points) is refined again with the
  // dmi and contact weights scaled by each of guard_interaction_scales in turn, until one is
  // within that; where none is, the window is kept as it started. The defaults were chosen on the
  // validation split of training characters only (tools/validation_sweep.sh; docs/QUALITY.md):
  // no validation target more penetrated than by Copy, and the lowest sum of the per-target mean
  // contact and penetration ratios.
  bool guard = true;
  double guard_tolerance = 0.25, guard_relative = 0.25;
  std::vector<double> guard_interaction_scales{0.25, 0};
  std::ostream* guard_log = nullptr;  // where to say how often the guard acted (null: nowhere)
  RetargetProgress progress;  // none: silent
};

// The retargeted clip on the target's skeleton, at the input's frame time and frame count.
geo::MixamoClip retarget_clip(const PreparedCharacter& source, const PreparedCharacter& target,
                              const geo::MixamoClip& input, const RetargetOptions& options);

// What `meshret retarget` runs for one clip: retarget_clip, or plain Copy (meshret::copy_retarget,
// on the input's own frames) when there is neither a model nor a refinement to run.
geo::MixamoClip retarget_or_copy(const PreparedCharacter& source, const PreparedCharacter& target,
                                 const geo::MixamoClip& input, const RetargetOptions& options);

// Writes a result (on the target's T-pose skeleton) onto the user's own rig as the target's file
// has it: a target that was A-posed in its file gets the clip back on that rest pose (and a glTF
// file that rest mesh), and the joints their names in the file. The format is the extension's
// (.bvh, .glb, .gltf); written atomically.
void write_on_file_rig(const std::string& path, const PreparedCharacter& target, const geo::MixamoClip& result);

// What `meshret retarget` refines with by default: RefineOptions{}.iterations steps per window
// and the defaults above.
RetargetOptions default_refinement();

// Every setting of the refinement (steps, step sizes, gates, weights, guard) as one line of text,
// for the files whose content depends on them (train/distill.h).
std::string describe_refinement(const RetargetOptions& options);

// The same with the model and no refinement.
geo::MixamoClip retarget_with_model(MeshRetModel<float>& model, const PreparedCharacter& source,
                                    const PreparedCharacter& target, const geo::MixamoClip& input);

}  // namespace meshret
