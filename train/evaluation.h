#pragma once
// The evaluation table: every source/target/clip of a dataset that has a ground truth, Copy and
// the model side by side, plus the peer outputs of other methods found in DIR/peers/ (see
// train/peer_outputs.h), grouped into the paper's four splits (seen or unseen target character
// x seen or unseen motion, by the dataset's split).
//
// A ground truth for clip C of A on B is DIR/ground_truth/A__B/C.bvh, or else DIR/motions/B/C.bvh
// when it has the same number of frames (Mixamo's own retargeting of the same motion).
//
// Methods are compared per (target, clip) pair: when they do not all cover the same pairs (a
// peer's few files against Copy's every triple), the table adds the means over the pairs that
// every method has.

#include <iosfwd>
#include <string>
#include <vector>

#include "meshret/evaluate.h"
#include "meshret/model.h"
#include "meshret/retarget.h"
#include "train/dataset.h"

namespace meshret::train {

struct EvalRow {
  std::string method, source, target, clip, split;
  RetargetMetrics metrics;
  bool source_in_dataset = true;  // false for a peer whose source character is not loaded
  // What the contact error and "source %" compare with: "source" (the source clip on its
  // character) or "ground truth" (the ground truth on the target, for a peer without its source).
  std::string reference = "source";
  int frames = 0;  // frames compared, at 30 fps
};

struct EvalOptions {
  std::string split = "test";  // test (unseen character or motion), train, or all
  // With targets: every clip (of `sources`, of `clips`, when given) onto each of these characters,
  // with a ground truth where the dataset has one and without one elsewhere (MSE left out there);
  // the split is not consulted. Without: the triples of `split` that have a ground truth.
  std::vector<std::string> targets, sources, clips;
  std::string group = "split";  // what the means are taken over: "split" or "target"
  int max_frames = 0;          // 0: whole clips
  std::string out_dir;         // when set, the retargeted BVH files are written there
  bool peers = true;           // also the rows of DIR/peers/METHOD/*.bvh
  RetargetOptions refine;      // refine.refine > 0: also the rows Copy+refine (and MeshRet+refine)
  bool refine_model = true;    // with a model and refine.refine > 0: also MeshRet+refine
};

// Model may be null (Copy only). Under MPI (train/distributed.h) every rank computes every
// size()-th triple and rank 0 returns all the rows, in one process's order; the others, none.
std::vector<EvalRow> evaluate_dataset(const data::Dataset& d, MeshRetModel<float>* model, const EvalOptions& options,
                                      std::ostream& log);

// "seen char / unseen motion" and so on, or "all" when the dataset has no split.
std::string split_of(const data::Dataset& d, const std::string& target, const std::string& clip);
// Whether a triple of that split belongs to --split test, train or all.
bool split_wanted(const std::string& option, const std::string& split);
// The ground truth of clip C of A on B (see above), or "" when there is no file.
std::string ground_truth_file(const data::Dataset& d, const std::string& a, const std::string& b,
                              const std::string& clip);

// The mean of each metric over a group's rows of one method ("mean of all" for every group); the
// group is the row's split or, with group "target", its target character. Each metric is
// averaged over the rows that have it: the MSE over those with a ground truth (NaN when none has).
struct MethodMean {
  std::string split, method;
  int rows = 0;
  RetargetMetrics metrics;  // means; contact_pairs is the sum
};
std::vector<MethodMean> method_means(const std::vector<EvalRow>& rows, const std::string& group = "split");
// The rows whose (target, clip) pair every method in `rows` has.
std::vector<EvalRow> rows_on_common_pairs(const std::vector<EvalRow>& rows);

// The aligned text table with per-split and overall means per method, the same on the common
// pairs when methods cover different pairs, and footnotes for rows measured against the ground truth.
// Then, per group and method, each metric's mean over the Copy mean of the same rows (ratios
// against Copy on the same triples).
void print_table(const std::vector<EvalRow>& rows, std::ostream& out, const std::string& group = "split");
// Every row (CSV), or every row and the means (JSON: "rows", "means", "common_pairs",
// "common_means"); both written to a temporary file, then renamed over `path`.
void write_csv(const std::vector<EvalRow>& rows, const std::string& path);
void write_json(const std::vector<EvalRow>& rows, const std::string& path);

}  // namespace meshret::train
