#pragma once
// The evaluation table: every source/target/clip of a dataset that has a ground truth, Copy and
// the model side by side, grouped into the paper's four splits (seen or unseen target character
// x seen or unseen motion, by the dataset's split).
//
// A ground truth for clip C of A on B is DIR/ground_truth/A__B/C.bvh, or else DIR/motions/B/C.bvh
// when it has the same number of frames (Mixamo's own retargeting of the same motion).

#include <iosfwd>
#include <string>
#include <vector>

#include "meshret/evaluate.h"
#include "meshret/model.h"
#include "train/dataset.h"

namespace meshret::cli {

struct EvalRow {
  std::string method, source, target, clip, split;
  RetargetMetrics metrics;
};

struct EvalOptions {
  std::string split = "test";  // test (unseen character or motion), train, or all
  int max_frames = 0;          // 0: whole clips
  std::string out_dir;         // when set, the retargeted BVH files are written there
};

// Model may be null (Copy only).
std::vector<EvalRow> evaluate_dataset(const data::Dataset& d, MeshRetModel<float>* model, const EvalOptions& options,
                                      std::ostream& log);

// The aligned text table with per-split and overall means per method.
void print_table(const std::vector<EvalRow>& rows, std::ostream& out);
void write_csv(const std::vector<EvalRow>& rows, const std::string& path);

}  // namespace meshret::cli
