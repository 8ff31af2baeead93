#pragma once
// Retargeting a whole clip of any length with a trained model: the clip is resampled to 30 fps,
// cut into windows of T frames with a hop of T/2, and the windows' 6-D predictions are blended
// with triangular weights (so there are no seams), turned back into rotations, and resampled to
// the input's frame time. The target's root is the source's scaled by the hip heights.

#include "meshret/model.h"
#include "train/dataset.h"

namespace meshret::cli {

geo::MixamoClip retarget_with_model(MeshRetModel<float>& model, const data::CharacterData& source,
                                    const data::CharacterData& target, const geo::MixamoClip& input);

}  // namespace meshret::cli
