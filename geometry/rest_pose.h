// Rest poses other than the T-pose (A-poses, arms forward): straightening the arm chains to the
// T-pose the method's conventions assume, recording the change, and moving clips between the
// file's rest pose and the T-pose.
//
// The change is a pose: each upper arm and forearm is rotated (the smallest rotation, about its
// joint) so that its bone points along +X (left) or -X (right), the hands following their
// forearm; the shoulders (clavicles), spine, head and legs keep theirs. The new rest mesh is the
// one that skinning into the file's pose would give the file's mesh (geo::unskin_inverse: the
// original T-posed mesh, where the file was made by posing it); the new rest joints are the
// posed joints.
//
// A joint's frame in the world: rest_T = D_j rest_file, with D_j the world rotation of the
// change (identity off the arms). A clip of world rotations W_j (from the file's rest) is, from
// the T rest, W_j D_j^T; in local (parent-relative, world-aligned offsets, as BVH) terms:
//   local_T = D_parent local_file D_j^T,     local_file = D_parent^T local_T D_j.
//
// Legend: J = 22 joints, T frames.  Q: T*J x 4 (w, x, y, z).
#pragma once

#include "geometry/mixamo_clip.h"
#include "geometry/skeleton.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace geo {

struct RestPoseChange {
  std::vector<Eigen::Matrix3d> world;  // J: D_j; empty when the rest pose was kept
  Skeleton file_skeleton;              // the rest skeleton before the change (project units, axes)
  Eigen::MatrixX3d file_vertices;      // the rest mesh before the change (to_t_pose sets it)
  double max_angle_deg = 0;            // the largest arm rotation of the change
  bool active() const { return !world.empty(); }
};

// Arm bones closer than this to the T-pose are left alone: Mixamo's own T-poses are a few
// degrees off, an A-pose is 30 to 50.
constexpr double kTPoseToleranceDeg = 15.0;

// The change that puts `skeleton`'s arms horizontal; inactive when every upper arm and forearm
// is already within tolerance_deg of it.
RestPoseChange t_pose_change(const Skeleton& skeleton, double tolerance_deg = kTPoseToleranceDeg);

// The local rotations (J x 4) that pose the file's rest skeleton into the T-pose.
Eigen::MatrixX4d change_pose(const RestPoseChange& change);

// The file's rest skeleton posed by the change: the T-pose skeleton.
Skeleton t_pose_skeleton(const RestPoseChange& change);

// A clip measured from the file's rest pose -> from the T rest (skeleton: the T one), and back
// (skeleton: change.file_skeleton). Root positions are unchanged; world joint positions too.
MixamoClip clip_to_t_pose(const MixamoClip& clip, const RestPoseChange& change);
MixamoClip clip_to_file_rest(const MixamoClip& clip, const RestPoseChange& change);

}  // namespace geo
