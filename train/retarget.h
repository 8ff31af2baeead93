#pragma once
// Retargeting a whole clip of any length: Copy, the trained model, and either followed by the
// geometry-aware refinement (meshret/refine.h). The clip is resampled to 30 fps and cut into
// windows of T frames with a hop of T/2; the windows' 6-D results are blended with triangular
// weights (so there are no seams), turned back into rotations, and resampled to the input's frame
// time. The target's root is the source's scaled by the hip heights.

#include <iosfwd>

#include "meshret/model.h"
#include "meshret/refine.h"
#include "train/dataset.h"

namespace meshret::cli {

struct RetargetOptions {
  MeshRetModel<float>* model = nullptr;  // null: start from Copy
  int refine = 0;                        // refinement iterations per window (0: none)
  RefineOptions refine_options;          // its weights and settings (iterations are `refine`)
  int window = 30;                       // frames per refinement window (the model uses its own)
  // The penetration guard: a refined window whose penetration metric exceeds its start's by more
  // than guard_tolerance (percentage points) is refined again without the dmi and contact terms,
  // and kept as it started where that does not bring it within the tolerance either.
  bool guard = false;
  double guard_tolerance = 0.25;
  std::ostream* guard_log = nullptr;  // where to say how often the guard acted (null: nowhere)
  bool progress = false;                 // a progress bar over the refinement's windows
};

// The retargeted clip on the target's skeleton, at the input's frame time and frame count.
geo::MixamoClip retarget_clip(const data::CharacterData& source, const data::CharacterData& target,
                              const geo::MixamoClip& input, const RetargetOptions& options);

// The same with the model and no refinement.
geo::MixamoClip retarget_with_model(MeshRetModel<float>& model, const data::CharacterData& source,
                                    const data::CharacterData& target, const geo::MixamoClip& input);

}  // namespace meshret::cli
