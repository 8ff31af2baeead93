// The companion skinning-weights file for OBJ characters (text, '#' comments, any whitespace,
// LF or CRLF):
//
//   meshret_weights 1
//   joint Hips - 0 96.3 0          name, parent name ('-' for the root), OFFSET x y z (cm)
//   joint Spine Hips 0 9.8 -1.1    ... one line per joint of the 22-joint skeleton, any order;
//   ...                            the parents must be those of docs/DESIGN.md. Optional: without
//                                  joint lines the skeleton must come from elsewhere.
//   vertices 3504                  must equal the OBJ's vertex count
//   w 0 Hips 0.75 Spine 0.25       vertex index (0-based), then joint/weight pairs
//   w 1 LeftArm 1
//   ...                            every vertex needs exactly one 'w' line
//
// Joint names may carry a 'mixamorig:' prefix. Weights are non-negative; rows are renormalised
// by the Character checks.
#pragma once

#include "geometry/skeleton.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace geo {

struct WeightsFile {
  bool has_skeleton = false;
  Skeleton skeleton;   // 22 joints in the standard order when has_skeleton
  Eigen::MatrixXd W;   // V x 22
};

struct WeightsReadResult {
  WeightsFile file;
  std::string error;  // names the file and line
  std::vector<std::string> warnings;
  bool ok() const { return error.empty(); }
};

// expected_vertices >= 0: the 'vertices' line must say this (checked before allocating).
WeightsReadResult read_weights_file(const std::string& path, long expected_vertices = -1);
// Returns "" or an error. skeleton may be null (no joint lines written).
std::string write_weights_file(const std::string& path, const Eigen::MatrixXd& W, const Skeleton* skeleton);

}  // namespace geo
