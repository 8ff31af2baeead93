// Resampling a clip to another frame time (docs/DESIGN.md: clips go to 30 fps by quaternion slerp).
//
// Legend: T frames, J joints.   Q  T*J x 4 (w, x, y, z),  root  T x 3
//
// Output frame k samples time k * frame_time_out, for every such time within the clip; joint
// rotations by slerp between the two neighbouring input frames, the root position linearly.
// Sample times that fall on an input frame (within 1e-9 frames) copy it exactly, so 60 -> 30 fps
// is exactly every second frame.
#pragma once

#include <Eigen/Core>

namespace geo {

void resample_clip(const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root, int joints, double frame_time_in,
                   double frame_time_out, Eigen::MatrixX4d& Q_out, Eigen::MatrixX3d& root_out);

}  // namespace geo
