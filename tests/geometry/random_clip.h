// Random clips on a skeleton and their world joint positions, for the loader and rest-pose tests.
#pragma once

#include "geometry/forward_kinematics.h"
#include "geometry/mixamo_clip.h"
#include "geometry/rotation.h"

#include <Eigen/Geometry>

#include <random>

namespace geo_test {

// `frames` poses of random local rotations (axis-angle components ~ N(0, sigma) radians) on
// `skeleton`, the root moving by `step` cm per frame from its rest position; 30 fps.
inline geo::MixamoClip random_clip(const geo::Skeleton& skeleton, int frames, unsigned seed = 3, double sigma = 0.4,
                                   const Eigen::RowVector3d& step = Eigen::RowVector3d(2.0, 0.5, -1.0)) {
  geo::MixamoClip clip;
  clip.skeleton = skeleton;
  clip.frame_time = 1.0 / 30;
  clip.Q.resize(int64_t(frames) * geo::kMixamoJoints, 4);
  clip.root.resize(frames, 3);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, sigma);
  for (int t = 0; t < frames; ++t) {
    for (int k = 0; k < geo::kMixamoJoints; ++k) {
      const Eigen::Vector3d aa(n(rng), n(rng), n(rng));
      clip.Q.row(int64_t(t) * geo::kMixamoJoints + k) =
          geo::quat_to_row(Eigen::Quaterniond(Eigen::AngleAxisd(aa.norm(), aa.normalized()))).transpose();
    }
    clip.root.row(t) = skeleton.offsets.row(0) + t * step;
  }
  return clip;
}

// World joint positions of every frame (T*22 x 3).
inline Eigen::MatrixX3d joints_of(const geo::MixamoClip& clip) {
  geo::Matrix3dList R;
  Eigen::MatrixX3d P;
  geo::forward_kinematics(clip.skeleton, clip.Q, clip.root, R, P);
  return P;
}

}  // namespace geo_test
