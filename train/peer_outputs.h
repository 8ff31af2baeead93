#pragma once
// Peer outputs: BVH files that another method (R2ET, say) retargeted, evaluated as rows of the
// same table as Copy and the model.
//
// A peer file is DIR/peers/METHOD/SOURCE_to_TARGET_CLIP.bvh: CLIP performed by SOURCE, retargeted
// by METHOD onto TARGET. The method's name is the folder's, upper-cased when the folder is all
// lower case ("r2et" -> "R2ET"); folders named Copy or MeshRet (eval's own methods) are skipped.
// File names may shorten the target to its first words: TARGET is the loaded character whose name
// equals it, or else the only one whose name starts with TARGET + "_" ("Warrok" ->
// "Warrok_W_Kurniawan"); of several readings of the name, an exact character name wins over a
// shortened one, and a longer one over a shorter. SOURCE is everything before the first "_to_".
//
// The ground truth is the one the table uses for CLIP on TARGET: that of the peer's own source
// when there is one (DIR/ground_truth/SOURCE__TARGET/CLIP.bvh or DIR/motions/TARGET/CLIP.bvh),
// otherwise that of a dataset clip named CLIP (performed by a character other than TARGET).
// The peer's result plays on TARGET's skeleton, as Copy's and the model's do, and is compared
// with the ground truth over their common length at 30 fps (cut to --frames).
//
// The contact error and the source's penetration need the source motion. When SOURCE is a
// loaded character that performed CLIP in the dataset, that clip is the reference (as for Copy;
// it must then have as many frames as the ground truth, the table's "same motion" rule).
// Otherwise (R2ET's "Robot" is not in the data) the ground truth on TARGET stands in for it:
// the contact error then measures the contacts lost against the ground truth, and "source %" is
// the ground truth's own penetration; the table marks such rows.
//
// A peer that cannot be evaluated (no such character, no ground truth, a file that does not
// read) is skipped with the reason.

#include <string>
#include <vector>

#include "train/evaluation.h"

namespace meshret::train {

struct PeerOutput {
  std::string file, method, source, target, clip;  // target: the character's full name
  std::string ground_truth;                        // the ground-truth BVH
  int source_clip = -1;  // index into Dataset::clips of SOURCE's CLIP, -1 when not in the dataset
};

struct PeerSearch {
  std::vector<PeerOutput> peers;
  std::vector<std::string> skipped;  // "file: reason"
};

// Every DIR/peers/*/*.bvh of the dataset folder, matched to its target, clip and ground truth.
PeerSearch find_peer_outputs(const data::Dataset& d);

// The target and clip named by `rest`, the part of a file name after "SOURCE_to_": the index of
// the target character and the clip's name, or -1 and the reason in `error`.
int match_peer_target(const data::Dataset& d, const std::string& rest, std::string& clip, std::string& error);

// One peer's row; fails (naming the file) when a BVH does not read or the lengths do not fit.
EvalRow evaluate_peer_output(const data::Dataset& d, const PeerOutput& peer, const EvalOptions& options,
                             std::ostream& log);

}  // namespace meshret::train
