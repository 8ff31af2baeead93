// FBX animations (with or without a skin; any format assimp reads) -> a BVH-equivalent
// BvhFile, so that reduce_to_mixamo turns it into a clip exactly as it does a BVH.
//
// The skeleton is the subtree of the node standing for Hips (by the joint map or the names; else
// the shallowest animated node), without mesh nodes. Its rest pose is the bind pose where the
// file has a skin (bone offset matrices, as in character_fbx.h), else the nodes' own transforms.
// The animation (the first one with channels, or `animation`) is sampled at its frame rate
// (assimp's ticks per second, which its FBX importer sets to the file's frame rate) from its
// first to its last key: positions and scales linearly, rotations by slerp, nodes without a
// channel held at their rest transform. Nodes above the skeleton (an Armature, assimp's root)
// take part with their own transforms, so their scale and rotation reach the world pose.
//
// The BVH encodes each joint's rotation relative to its rest pose with world-aligned OFFSETs
// (the rest world position differences): world rotation W_j(t) = R_j(t) R_j(rest)^-1, local
// W_parent^T W_j; the root gets position channels (its world position). Joint translations other
// than the root's are not kept (BVH-style rigid bones); the largest deviation they cause is
// measured and reported in a warning above position_tolerance. Units and axes are the file's
// (UnitScaleFactor, UpAxis/CoordAxis), or the given ones, applied to the world poses.
#pragma once

#include "formats/bvh_file.h"
#include "formats/joint_map.h"

#include <string>

namespace geo {

struct FbxMotionOptions {
  JointNameMap joint_map;
  double unit_scale = 0;  // cm per unit; 0: the file's UnitScaleFactor (cm when it states none)
  bool use_file_axes = true;
  int animation = -1;          // -1: the first animation with channels
  double position_tolerance = 0.01;  // cm
  BvhReadOptions read;         // frame-time snapping
};

BvhReadResult read_fbx_motion(const std::string& path, const FbxMotionOptions& options = {});
// The same from the file's bytes in memory; `path` names it in messages (and its extension the format).
BvhReadResult read_fbx_motion_bytes(const std::string& bytes, const std::string& path,
                                    const FbxMotionOptions& options = {});

}  // namespace geo
