#include "formats/motion_fbx.h"

#include "formats/assimp_scene.h"
#include "geometry/rotation.h"

#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace geo {

namespace {

// Index of the last key at or before t (0 when t precedes every key).
template <class Key>
unsigned key_before(const Key* keys, unsigned n, double t) {
  unsigned lo = 0, hi = n;
  while (hi - lo > 1) {
    const unsigned mid = (lo + hi) / 2;
    (keys[mid].mTime <= t ? lo : hi) = mid;
  }
  return lo;
}

Eigen::Vector3d sample(const aiVectorKey* keys, unsigned n, double t) {
  const unsigned i = key_before(keys, n, t);
  const aiVector3D& a = keys[i].mValue;
  if (i + 1 >= n || t <= keys[i].mTime) return Eigen::Vector3d(a.x, a.y, a.z);
  const aiVector3D& b = keys[i + 1].mValue;
  const double u = (t - keys[i].mTime) / std::max(keys[i + 1].mTime - keys[i].mTime, 1e-12);
  return (1 - u) * Eigen::Vector3d(a.x, a.y, a.z) + u * Eigen::Vector3d(b.x, b.y, b.z);
}

Eigen::Quaterniond sample(const aiQuatKey* keys, unsigned n, double t) {
  const unsigned i = key_before(keys, n, t);
  const aiQuaternion& a = keys[i].mValue;
  const Eigen::Quaterniond qa(a.w, a.x, a.y, a.z);
  if (i + 1 >= n || t <= keys[i].mTime) return qa.normalized();
  const aiQuaternion& b = keys[i + 1].mValue;
  const double u = (t - keys[i].mTime) / std::max(keys[i + 1].mTime - keys[i].mTime, 1e-12);
  return slerp(qa.normalized(), Eigen::Quaterniond(b.w, b.x, b.y, b.z).normalized(), u);
}

// The channel's local transform at time t (T * R * S, as assimp composes them); a missing
// component keeps the rest transform's.
Eigen::Matrix4d channel_local(const aiNodeAnim* ch, double t, const Eigen::Matrix4d& rest) {
  Eigen::Affine3d rest_a(rest);
  Eigen::Matrix3d rot, scale;
  rest_a.computeRotationScaling(&rot, &scale);
  Eigen::Vector3d p = rest.block<3, 1>(0, 3), s = scale.diagonal();
  Eigen::Quaterniond q(rot);
  if (ch->mNumPositionKeys) p = sample(ch->mPositionKeys, ch->mNumPositionKeys, t);
  if (ch->mNumRotationKeys) q = sample(ch->mRotationKeys, ch->mNumRotationKeys, t);
  if (ch->mNumScalingKeys) s = sample(ch->mScalingKeys, ch->mNumScalingKeys, t);
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = q.toRotationMatrix() * s.asDiagonal();
  M.block<3, 1>(0, 3) = p;
  return M;
}

bool finite_keys(const aiNodeAnim* ch) {
  for (unsigned i = 0; i < ch->mNumPositionKeys; ++i) {
    const aiVectorKey& k = ch->mPositionKeys[i];
    if (!std::isfinite(k.mTime) || !std::isfinite(k.mValue.x) || !std::isfinite(k.mValue.y) || !std::isfinite(k.mValue.z))
      return false;
  }
  for (unsigned i = 0; i < ch->mNumRotationKeys; ++i) {
    const aiQuatKey& k = ch->mRotationKeys[i];
    if (!std::isfinite(k.mTime) || !std::isfinite(k.mValue.w) || !std::isfinite(k.mValue.x) ||
        !std::isfinite(k.mValue.y) || !std::isfinite(k.mValue.z))
      return false;
  }
  for (unsigned i = 0; i < ch->mNumScalingKeys; ++i) {
    const aiVectorKey& k = ch->mScalingKeys[i];
    if (!std::isfinite(k.mTime) || !std::isfinite(k.mValue.x) || !std::isfinite(k.mValue.y) || !std::isfinite(k.mValue.z))
      return false;
  }
  return true;
}

// The animation to read: the one asked for, else the first with an animated node; an error or "".
std::string choose_animation(const aiScene* s, const std::string& path, const FbxMotionOptions& o,
                             const aiAnimation*& anim, BvhReadResult& res) {
  anim = nullptr;
  if (o.animation >= 0) {
    if (unsigned(o.animation) >= s->mNumAnimations)
      return path + ": has " + std::to_string(s->mNumAnimations) + " animation(s), no animation " +
             std::to_string(o.animation);
    anim = s->mAnimations[o.animation];
  } else {
    for (unsigned a = 0; a < s->mNumAnimations && !anim; ++a)
      if (s->mAnimations[a]->mNumChannels) anim = s->mAnimations[a];
  }
  if (!anim || anim->mNumChannels == 0)
    return path + ": no animation (no animated node): a motion file needs an animation take";
  if (s->mNumAnimations > 1)
    res.warnings.push_back(path + ": " + std::to_string(s->mNumAnimations) + " animations; using '" +
                           std::string(anim->mName.C_Str()) + "'");
  return "";
}

// The animation's channels by the node they move; an error or "".
using Channels = std::unordered_map<int, const aiNodeAnim*>;
std::string animation_channels(const AssimpFile& f, const aiAnimation* anim, const std::string& path, Channels& channel,
                               BvhReadResult& res) {
  for (unsigned c = 0; c < anim->mNumChannels; ++c) {
    const aiNodeAnim* ch = anim->mChannels[c];
    const int n = f.find(ch->mNodeName.C_Str());
    if (n < 0) {
      res.warnings.push_back(path + ": animation channel for '" + std::string(ch->mNodeName.C_Str()) + "', which is no node; ignored");
      continue;
    }
    if (!finite_keys(ch)) return path + ": animation channel of '" + f.nodes[size_t(n)].name + "' has non-finite keys";
    channel[n] = ch;
  }
  if (channel.empty()) return path + ": no animation channel of '" + std::string(anim->mName.C_Str()) + "' moves a node of the file";
  return "";
}

// The node standing for Hips: by the joint map, else by a guessed map, else the shallowest
// animated node (with a warning).
int skeleton_root(const AssimpFile& f, const Channels& channel, const std::string& path, const FbxMotionOptions& o,
                  BvhReadResult& res) {
  int root = -1;
  for (size_t n = 0; n < f.nodes.size() && root < 0; ++n)
    if (mapped_joint_name(f.nodes[n].name, o.joint_map) == "Hips") root = int(n);
  if (root < 0) {
    std::vector<std::string> names;
    for (const AssimpNode& n : f.nodes) names.push_back(n.name);
    const JointMapGuess g = guess_joint_map(names);
    for (const auto& [name, joint] : g.map)
      if (joint == "Hips") root = f.find(name);
  }
  if (root < 0) {
    std::vector<int> depth(f.nodes.size(), 0);
    for (size_t n = 1; n < f.nodes.size(); ++n) depth[n] = depth[size_t(f.nodes[n].parent)] + 1;
    for (const auto& [n, ch] : channel)
      if (root < 0 || depth[size_t(n)] < depth[size_t(root)]) root = n;
    res.warnings.push_back(path + ": no joint named Hips; the skeleton is taken from the shallowest animated node '" +
                           f.nodes[size_t(root)].name + "'");
  }
  return root;
}

// The skeleton: the nodes of root's subtree, meshes parented to a bone left out, in file order.
// joint_of_node maps a node to its joint (-1 outside).
std::vector<int> skeleton_nodes(const AssimpFile& f, int root, std::vector<int>& joint_of_node) {
  std::vector<int> nodes;
  joint_of_node.assign(f.nodes.size(), -1);
  for (size_t n = size_t(root); n < f.nodes.size(); ++n) {
    const bool top = int(n) == root;
    const int p = f.nodes[n].parent;
    if (!top && (p < 0 || joint_of_node[size_t(p)] < 0)) continue;  // outside the subtree
    if (f.nodes[n].node->mNumMeshes) continue;                     // a mesh parented to a bone
    joint_of_node[n] = int(nodes.size());
    nodes.push_back(int(n));
  }
  return nodes;
}

// When the frames are sampled, in the animation's ticks.
struct SampleTimes {
  double fps = 30, t0 = 0, step = 1;
  int frames = 0;
};
std::string sample_times(const aiAnimation* anim, const Channels& channel, const std::string& path, SampleTimes& out,
                         BvhReadResult& res) {
  double tps = anim->mTicksPerSecond;
  double fps = tps;
  if (!(tps > 0) || !std::isfinite(tps)) {
    tps = fps = 30;
    res.warnings.push_back(path + ": the animation states no ticks per second; taken as 30 fps");
  } else if (tps > 1000) {
    fps = 30;  // ticks are not frames (a millisecond clock): sample at 30 fps
  }
  double t0 = 1e300, t1 = -1e300;
  for (const auto& [n, ch] : channel) {
    for (unsigned i : {0u, ch->mNumPositionKeys - 1})
      if (ch->mNumPositionKeys) t0 = std::min(t0, ch->mPositionKeys[i].mTime), t1 = std::max(t1, ch->mPositionKeys[i].mTime);
    for (unsigned i : {0u, ch->mNumRotationKeys - 1})
      if (ch->mNumRotationKeys) t0 = std::min(t0, ch->mRotationKeys[i].mTime), t1 = std::max(t1, ch->mRotationKeys[i].mTime);
  }
  if (t0 > t1) return path + ": the animation '" + std::string(anim->mName.C_Str()) + "' has no keys";
  const double step = tps / fps;
  const int T = int(std::floor((t1 - t0) / step + 1e-6)) + 1;
  if (T > 10000000) return path + ": implausibly long animation (" + std::to_string(T) + " frames)";
  out = {fps, t0, step, T};
  return "";
}

// The BVH hierarchy of the skeleton nodes: offsets from the bind pose in project units and axes
// (A), end sites on the leaves.
void bvh_hierarchy(const AssimpFile& f, const std::vector<int>& nodes, const std::vector<int>& joint_of_node,
                   const std::vector<Eigen::Matrix4d>& bind, const Eigen::Matrix3d& A, BvhFile& bvh) {
  const int J = int(nodes.size());
  for (int j = 0; j < J; ++j) {
    const int n = nodes[size_t(j)];
    BvhJoint bj;
    bj.name = f.nodes[size_t(n)].name;
    bj.parent = j == 0 ? -1 : joint_of_node[size_t(f.nodes[size_t(n)].parent)];
    const Eigen::Vector3d p = A * bind[size_t(n)].block<3, 1>(0, 3);
    bj.offset = j == 0 ? p : Eigen::Vector3d(p - A * bind[size_t(nodes[size_t(bj.parent)])].block<3, 1>(0, 3));
    if (j == 0) bj.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition};
    bj.channels.insert(bj.channels.end(), {BvhChannel::Zrotation, BvhChannel::Xrotation, BvhChannel::Yrotation});
    bvh.joints.push_back(bj);
  }
  for (int j = 0; j < J; ++j)
    if (std::none_of(bvh.joints.begin(), bvh.joints.end(), [&](const BvhJoint& b) { return b.parent == j; })) {
      bvh.joints[size_t(j)].has_end_site = true;
      const Eigen::Vector3d& off = bvh.joints[size_t(j)].offset;
      bvh.joints[size_t(j)].end_site = j ? Eigen::Vector3d(0.5 * off) : Eigen::Vector3d(0, 1, 0);
    }
}

// Samples the animation into the BVH's motion: per frame the world transforms of the needed
// nodes, then each joint's rotation from its rest, relative to its parent. The largest distance
// of a joint from its rigid bone is reported, since animated translations and scales are not kept.
void sample_motion(const AssimpFile& f, const Channels& channel, const std::vector<int>& nodes,
                   const std::vector<Eigen::Matrix4d>& bind, const Eigen::Matrix3d& C, const Eigen::Matrix3d& A,
                   const SampleTimes& times, const std::string& path, const FbxMotionOptions& o, BvhReadResult& res) {
  BvhFile& bvh = res.bvh;
  const int J = int(nodes.size()), T = times.frames;
  // The nodes whose transforms a skeleton joint's world pose depends on.
  std::vector<char> needed(f.nodes.size(), 0);
  for (int n : nodes)
    for (int a = n; a >= 0 && !needed[size_t(a)]; a = f.nodes[size_t(a)].parent) needed[size_t(a)] = 1;
  Eigen::MatrixX4d Q(int64_t(T) * J, 4);
  Eigen::MatrixX3d L(int64_t(T) * J, 3);
  std::vector<Eigen::Matrix4d> G(f.nodes.size());
  std::vector<Eigen::Matrix3d> Wr(static_cast<size_t>(J));
  double worst = 0;
  int worst_t = 0, worst_j = 0;
  for (int t = 0; t < T; ++t) {
    const double time = times.t0 + t * times.step;
    for (size_t n = 0; n < f.nodes.size(); ++n) {
      if (!needed[n]) continue;
      auto it = channel.find(int(n));
      const Eigen::Matrix4d local = it != channel.end() ? channel_local(it->second, time, f.nodes[n].local) : f.nodes[n].local;
      const int p = f.nodes[n].parent;
      G[n] = p >= 0 ? Eigen::Matrix4d(G[size_t(p)] * local) : local;
    }
    for (int j = 0; j < J; ++j) {
      const int n = nodes[size_t(j)];
      // The world rotation from the rest pose, in project axes: C (R(t) R_rest^T) C^T.
      Wr[size_t(j)] = C * rotation_part(G[size_t(n)]) * rotation_part(bind[size_t(n)]).transpose() * C.transpose();
      const int pj = bvh.joints[size_t(j)].parent;
      const Eigen::Matrix3d local = pj < 0 ? Wr[size_t(j)] : Eigen::Matrix3d(Wr[size_t(pj)].transpose() * Wr[size_t(j)]);
      Q.row(int64_t(t) * J + j) = quat_to_row(matrix_to_quat(local)).transpose();
      const Eigen::Vector3d x = A * G[size_t(n)].block<3, 1>(0, 3);
      L.row(int64_t(t) * J + j) = (pj < 0 ? x : bvh.joints[size_t(j)].offset).transpose();
      if (pj >= 0) {
        const Eigen::Vector3d xp = A * G[size_t(nodes[size_t(pj)])].block<3, 1>(0, 3);
        const double e = (x - xp - Wr[size_t(pj)] * bvh.joints[size_t(j)].offset).norm();
        if (e > worst) worst = e, worst_t = t, worst_j = j;
      }
    }
  }
  bvh_set_pose(bvh, Q, L);
  if (worst > o.position_tolerance)
    res.warnings.push_back(path + ": joint '" + bvh.joints[size_t(worst_j)].name + "' moves " + std::to_string(worst) +
                           " cm off its rigid bone at frame " + std::to_string(worst_t) +
                           " (animated bone translations or scales are not kept)");
}

BvhReadResult read_fbx_motion_from(const std::string& path, const std::string* bytes, const FbxMotionOptions& o) {
  BvhReadResult res;
  AssimpFile f;
  if (std::string e = read_assimp_file(path, f, bytes); !e.empty()) return res.error = e, res;
  const aiAnimation* anim = nullptr;
  if (std::string e = choose_animation(f.scene, path, o, anim, res); !e.empty()) return res.error = e, res;
  Channels channel;
  if (std::string e = animation_channels(f, anim, path, channel, res); !e.empty()) return res.error = e, res;
  std::vector<int> joint_of_node;  // skeleton joint <-> node
  const std::vector<int> nodes = skeleton_nodes(f, skeleton_root(f, channel, path, o, res), joint_of_node);

  std::vector<Eigen::Matrix4d> bind;
  std::vector<char> is_bone;
  if (std::string e = bind_pose(f, bind, &is_bone); !e.empty()) return res.error = e, res;
  const bool skinned = std::any_of(is_bone.begin(), is_bone.end(), [](char b) { return b != 0; });

  // Units and axes applied to world poses: p' = A p, R' = C R C^T with C = axes.
  const double unit = o.unit_scale > 0 ? o.unit_scale : (f.unit_cm > 0 ? f.unit_cm : 1.0);
  const Eigen::Matrix3d C = o.use_file_axes ? f.axes : Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d A = unit * C;
  res.warnings.push_back(describe_units_and_axes(f, o.unit_scale > 0 ? o.unit_scale : f.unit_cm, o.use_file_axes) +
                         (skinned ? "; rest pose: the bind pose" : "; rest pose: the node transforms (no skin)"));

  SampleTimes times;
  if (std::string e = sample_times(anim, channel, path, times, res); !e.empty()) return res.error = e, res;
  BvhFile& bvh = res.bvh;
  bvh.frame_time = 1.0 / times.fps;
  if (o.read.snap_frame_time) {
    const double r = std::round(times.fps);
    if (r > 0 && std::abs(times.fps - r) <= o.read.snap_tolerance * times.fps) bvh.frame_time = 1.0 / r;
  }
  bvh_hierarchy(f, nodes, joint_of_node, bind, A, bvh);
  sample_motion(f, channel, nodes, bind, C, A, times, path, o, res);
  if (!bvh.motion.allFinite()) return res.error = path + ": the sampled animation is not finite", res;
  return res;
}

}  // namespace

BvhReadResult read_fbx_motion(const std::string& path, const FbxMotionOptions& options) {
  return read_fbx_motion_from(path, nullptr, options);
}

BvhReadResult read_fbx_motion_bytes(const std::string& bytes, const std::string& path, const FbxMotionOptions& options) {
  return read_fbx_motion_from(path, &bytes, options);
}

}  // namespace geo
