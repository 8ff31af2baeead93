// Reduce a BVH with the full Mixamo skeleton (65 or 57 joints, names with or without a
// 'mixamorig:' style prefix, extra joints such as a zero-OFFSET Pelvis between kept ones) to the
// 22 joints of docs/DESIGN.md, keeping the world transforms of the kept joints.
//
// Method: forward kinematics of the whole file, then for each kept joint k with kept parent p
// the new local rotation is R_p^T R_k (world rotations), the root gets R_Hips and the world
// Hips position. Rotations of dropped joints between kept ones are thereby folded into the kept
// child. The new OFFSETs are the rest (all channels zero) world differences, which is exact
// when the dropped in-between joints have zero OFFSET or do not rotate; the reduction measures
// how far world positions moved and warns when that exceeds position_tolerance.
//
// The clip it gives is geometry/mixamo_clip.h's.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "formats/bvh_file.h"
#include "geometry/mixamo_clip.h"
#include "geometry/skeleton.h"

namespace geo {

struct MixamoReductionOptions {
  // Optional joint-name map (file joint name, prefix stripped or not, -> one of the 22 names),
  // for skeletons named otherwise. Consulted before the built-in names.
  std::map<std::string, std::string> name_map;
  // Warn when a kept joint's world position moves by more than this (file units) in any frame.
  double position_tolerance = 1e-3;
};

struct MixamoReductionResult {
  MixamoClip clip;
  std::vector<int> source_joint;    // 22: index of each kept joint in the BVH
  double max_position_error = 0.0;  // largest world position change of a kept joint
  std::string error;
  std::vector<std::string> warnings;
  bool ok() const { return error.empty(); }
};

// `name` stands for the file in messages.
MixamoReductionResult reduce_to_mixamo(const BvhFile& bvh, const std::string& name,
                                       const MixamoReductionOptions& options = {});

// Reads "source_name target_name" pairs, one per line, '#' comments; the target is the last word
// (one of the 22), the source everything before it (so it may hold spaces); error names file and
// line.
std::string read_joint_name_map(const std::string& path, std::map<std::string, std::string>& map);

}  // namespace geo
