// BVH motion capture files: reader, writer, and the pose they encode.
//
// The reader takes the full format: ROOT / JOINT / End Site, any channel list per joint
// (position channels on any joint, rotation channels in any order), any frame time, LF or CRLF,
// tabs or spaces, joint names with spaces. One ROOT per file.
//
// Semantics (those of Blender's importer, which the Mixamo files follow):
//   rotation channels c1 c2 c3, listed in that order: R_local = R_c1 * R_c2 * R_c3 (intrinsic,
//   degrees in the file); a joint's local translation is its OFFSET, except that each position
//   channel present replaces that component (so the Mixamo root channels are the absolute hips
//   position and the root OFFSET is not added).
//
// Legend: T frames, J joints, C channels.
//   motion  T x C  channel values as in the file (degrees, file units)
//   Q       T*J x 4  local rotations (w, x, y, z), row t*J + j
//   L       T*J x 3  local translations, row t*J + j
#pragma once

#include "geometry/rotation.h"
#include "geometry/skeleton.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace geo {

enum class BvhChannel : int { Xposition = 0, Yposition, Zposition, Xrotation, Yrotation, Zrotation };
const char* bvh_channel_name(BvhChannel c);

struct BvhJoint {
  std::string name;
  int parent = -1;  // index into BvhFile::joints; parents come first (file order)
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<BvhChannel> channels;
  bool has_end_site = false;
  Eigen::Vector3d end_site = Eigen::Vector3d::Zero();
};

struct BvhFile {
  std::vector<BvhJoint> joints;
  double frame_time = 1.0 / 30.0;
  Eigen::MatrixXd motion;  // T x C

  int joint_count() const { return static_cast<int>(joints.size()); }
  int frame_count() const { return static_cast<int>(motion.rows()); }
  int channel_count() const;
  // Column of joint j's first channel in motion.
  std::vector<int> channel_offsets() const;
  std::vector<int> parents() const;
};

struct BvhReadOptions {
  // Frame times are often written rounded (0.016667): snap to 1/round(1/ft) when within
  // snap_tolerance relative, so that 60 -> 30 fps is exactly every second frame.
  bool snap_frame_time = true;
  double snap_tolerance = 1e-4;
};

struct BvhReadResult {
  BvhFile bvh;
  std::string error;                  // empty on success; names the file, the line, the problem
  std::vector<std::string> warnings;  // kept apart from the error
  bool ok() const { return error.empty(); }
};

BvhReadResult read_bvh(const std::string& path, const BvhReadOptions& options = {});
// The same from text in memory; `name` stands for the file in messages.
BvhReadResult read_bvh_text(const std::string& text, const std::string& name,
                            const BvhReadOptions& options = {});

struct BvhWriteOptions {
  int decimals = 6;  // Blender reads any; 6 keeps 1e-6 round trips of 6-decimal files
};
std::string write_bvh_text(const BvhFile& bvh, const BvhWriteOptions& options = {});
// Writes to a temporary file then renames it over path. Returns an error message, empty on
// success.
std::string write_bvh(const std::string& path, const BvhFile& bvh, const BvhWriteOptions& options = {});

// Decode every frame's local rotations and translations.
void bvh_pose(const BvhFile& bvh, Eigen::MatrixX4d& Q, Eigen::MatrixX3d& L);
// Encode local rotations and translations back into bvh.motion (resized to T frames): rotation
// channels by Euler decomposition in each joint's channel order, position channels from L.
void bvh_set_pose(BvhFile& bvh, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& L);

// World rotations and joint positions of every frame (T*J).
void bvh_forward_kinematics(const BvhFile& bvh, std::vector<Eigen::Matrix3d>& R, Eigen::MatrixX3d& P);

// The file's skeleton: names as written, parents, OFFSETs.
Skeleton bvh_skeleton(const BvhFile& bvh);

// A BVH for a clip on a skeleton: the root gets 6 channels (position, then rotation), every other
// joint 3 rotation channels in `axes` order; leaves get an End Site continuing their bone over
// half its length. Q is T*J x 4, root T x 3 (absolute root positions).
BvhFile make_bvh(const Skeleton& skeleton, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root,
                 double frame_time, const std::array<Axis, 3>& axes = {Axis::X, Axis::Y, Axis::Z});

}  // namespace geo
