// A synthetic dataset folder: characters, their clips, and the contact-preserving ground truth
// of every clip on every other character, with a manifest (layout in synth/README.md).
#pragma once

#include "formats/bvh_file.h"
#include "synth/character_generator.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace synth {

struct DatasetOptions {
  std::string out;       // the folder (created; existing files of the same names are replaced)
  int characters = 8;    // >= 1
  int clips = 40;        // in all, dealt round-robin over the characters and the 11 clip kinds
  uint64_t seed = 1;
  bool ground_truth = true;
  int source_attempts = 8;  // redraws of a clip whose contacts miss 0.5 cm on its own performer
  CharacterBuildOptions build;
};

struct DatasetReport {
  std::string error;  // empty on success
  std::vector<std::string> warnings;
  int characters = 0, clips = 0, contact_clips = 0, ground_truth_files = 0;
  double max_source_contact_error = 0;    // cm, over every source clip's contact frames
  int ground_truth_unreached = 0;         // ground-truth clips with a contact out of the target's reach
  double max_ground_truth_contact_error = 0;
  bool ok() const { return error.empty(); }
};

// Progress: (done, total, what is being written).
using Progress = std::function<void(int, int, const std::string&)>;

DatasetReport write_dataset(const DatasetOptions& options, const Progress& progress = {});

// A BVH of a clip on a 22-joint skeleton with its joints listed in hierarchy (depth-first)
// order, so that the file's motion columns follow the order in which the HIERARCHY lists the
// joints. (geo::make_bvh keeps the skeleton's own order, and geo::write_bvh_text writes the
// hierarchy depth-first but the motion columns in array order: for the 22-joint order, whose
// legs come before the arms in the array but after them depth-first, the two disagree.)
geo::BvhFile make_clip_bvh(const geo::Skeleton& skeleton, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root,
                           double frame_time);

// The body type of character i of a dataset (cycles thin, obese, average, heavy, random...).
BodyType dataset_body_type(int i);

}  // namespace synth
