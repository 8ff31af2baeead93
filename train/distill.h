#pragma once
// Distillation targets: the training clips, and their mirrors, retargeted by Copy+refine (the
// refinement that `meshret retarget` runs, meshret/retarget.h) onto every other training
// character, so that training can ask the network for in one forward pass what the refinement
// finds in seconds per window (the loss_distill term of meshret/losses.h, `train --distill W`).
//
// They are computed once per run and cached in the run folder (RUN/distill_targets.ckpt), keyed
// by everything that made them: the refinement's settings, the dataset folder, and every clip's
// name, frame count and performer and every target's name. A cache made otherwise is computed
// again, and a resumed run reads the cache its first start wrote.

#include <iosfwd>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "meshret/retarget.h"
#include "train/dataset.h"

namespace meshret::train {

class DistillTargets {
 public:
  // The teacher [T, 22, 6] (30 fps, the clip's frames) of the pick-th training clip, mirrored or
  // not, on target character `target` (an index into Dataset::characters); null when there is
  // none (the target is the clip's own performer).
  const Tensor<float>* find(int pick, bool mirrored, int target) const;
  size_t size() const { return teachers_.size(); }
  std::string key;  // what made them (see above)

 private:
  friend DistillTargets make_distill_targets(const data::Dataset&, const std::vector<const data::ClipData*>&,
                                             const std::vector<const data::ClipData*>&, const std::vector<int>&,
                                             const RetargetOptions&, const std::string&, const std::string&,
                                             std::ostream&, bool);
  std::map<std::tuple<int, bool, int>, Tensor<float>> teachers_;
};

// clips[i] is the i-th training clip as the trainer draws it and mirrored[i] its mirror (empty:
// no mirroring); characters the training characters (indices into d.characters). Computes, or
// reads from `cache_path`, the teacher of every (clip, mirrored, character) whose character is
// not the clip's performer. A progress bar on stderr with `progress`. The teachers are
// retarget_clip with `refine`: Copy+refine, or model+refine when refine.model is set; then
// `teacher` describes that model for the cache's key (its identity, not its path).
DistillTargets make_distill_targets(const data::Dataset& d, const std::vector<const data::ClipData*>& clips,
                                    const std::vector<const data::ClipData*>& mirrored,
                                    const std::vector<int>& characters, const RetargetOptions& refine,
                                    const std::string& teacher, const std::string& cache_path, std::ostream& log,
                                    bool progress);

}  // namespace meshret::train
