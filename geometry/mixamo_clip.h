// A motion on the 22-joint skeleton of docs/DESIGN.md: what every reader of a motion file gives
// (formats/file_formats.h), what retargeting takes and returns, what the writers write.
//
// Legend: T frames.  Q: T*22 x 4 local rotations (w, x, y, z), joint-major within a frame;
// root: T x 3 world positions of the Hips.
#pragma once

#include <Eigen/Core>

#include "geometry/skeleton.h"

namespace geo {

struct MixamoClip {
  Skeleton skeleton;  // the 22 joints; offsets from the file's rest pose
  Eigen::MatrixX4d Q;
  Eigen::MatrixX3d root;
  double frame_time = 1.0 / 30.0;
  int frame_count() const { return static_cast<int>(root.rows()); }
};

// Frames [start, start + count) of a clip, cut at its end (start within the clip, count >= 0).
MixamoClip clip_frames(const MixamoClip& clip, int start, int count);

}  // namespace geo
