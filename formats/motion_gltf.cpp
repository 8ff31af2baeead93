#include "formats/motion_gltf.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>

#include "formats/character_convention.h"
#include "geometry/forward_kinematics.h"
#include "formats/gltf_scene.h"
#include "files/input_file.h"
#include "geometry/rotation.h"

namespace geo {

namespace {

// One animated property of one node, with its keys.
struct Channel {
  int node = -1;
  enum Path { Translation, Rotation, Scale } path = Rotation;
  enum Interpolation { Linear, Step, Cubic } interpolation = Linear;
  Eigen::VectorXd times;
  Eigen::MatrixXd values;  // keys x 3 or 4 (x, y, z, w for rotations)

  Eigen::VectorXd at(double t) const {
    const Eigen::Index n = times.size();
    if (n == 1 || t <= times[0]) return values.row(0).transpose();
    if (t >= times[n - 1]) return values.row(n - 1).transpose();
    const Eigen::Index i = std::upper_bound(times.data(), times.data() + n, t) - times.data() - 1;
    const double span = times[i + 1] - times[i];
    const double u = interpolation == Step || span <= 0 ? 0.0 : (t - times[i]) / span;
    if (path != Rotation) return ((1 - u) * values.row(i) + u * values.row(i + 1)).transpose();
    const Eigen::Vector4d a = values.row(i).transpose(), b = values.row(i + 1).transpose();
    const Eigen::Quaterniond q = slerp(Eigen::Quaterniond(a[3], a[0], a[1], a[2]).normalized(),
                                       Eigen::Quaterniond(b[3], b[0], b[1], b[2]).normalized(), u);
    return Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
  }
};

// A node's translation, rotation and scale (its matrix is never animated: glTF forbids it).
struct Trs {
  Eigen::Vector3d t = Eigen::Vector3d::Zero(), s = Eigen::Vector3d::Ones();
  Eigen::Quaterniond r = Eigen::Quaterniond::Identity();
  Eigen::Matrix4d matrix() const {
    Eigen::Affine3d A = Eigen::Affine3d::Identity();
    A.translate(t);
    A.rotate(r);
    A.scale(s);
    return A.matrix();
  }
};

Trs node_trs(const tinygltf::Node& n) {
  Trs x;
  if (n.translation.size() == 3) x.t = Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]);
  if (n.rotation.size() == 4) x.r = Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]).normalized();
  if (n.scale.size() == 3) x.s = Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]);
  return x;
}

// The rotation nearest to M (the polar factor), and how far M is from being one.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M, double& off) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Eigen::Matrix3d U = svd.matrixU();
    U.col(2) *= -1;
    R = U * svd.matrixV().transpose();
  }
  off = (svd.singularValues().array() - 1).abs().maxCoeff();
  return R;
}

std::string read_channels(const GltfScene& scene, const tinygltf::Animation& anim, const std::string& where,
                          std::vector<Channel>& out, std::vector<std::string>& warnings) {
  const tinygltf::Model& m = scene.model;
  AccessorReader rd{m, scene.path, {}};
  bool cubic_warned = false;
  for (size_t c = 0; c < anim.channels.size(); ++c) {
    const tinygltf::AnimationChannel& ch = anim.channels[c];
    const std::string here = where + " channel " + std::to_string(c);
    Channel x;
    if (ch.target_path == "translation") x.path = Channel::Translation;
    else if (ch.target_path == "rotation") x.path = Channel::Rotation;
    else if (ch.target_path == "scale") x.path = Channel::Scale;
    else continue;  // morph target weights do not move joints
    if (ch.target_node < 0 || ch.target_node >= int(m.nodes.size())) return here + " targets a missing node";
    if (m.nodes[ch.target_node].matrix.size() == 16)
      return here + " animates node '" + m.nodes[ch.target_node].name + "', which has a matrix (glTF forbids that)";
    if (ch.sampler < 0 || ch.sampler >= int(anim.samplers.size())) return here + " refers to a missing sampler";
    const tinygltf::AnimationSampler& s = anim.samplers[ch.sampler];
    x.node = ch.target_node;
    x.interpolation = s.interpolation == "STEP" ? Channel::Step : s.interpolation == "CUBICSPLINE" ? Channel::Cubic : Channel::Linear;
    Eigen::MatrixXd times, values;
    if (!rd.read(s.input, "animation input", TINYGLTF_TYPE_SCALAR, times)) return rd.error;
    if (!rd.read(s.output, "animation output", x.path == Channel::Rotation ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3, values))
      return rd.error;
    const Eigen::Index n = times.rows();
    if (n == 0) return here + " has no keys";
    for (Eigen::Index i = 1; i < n; ++i)
      if (times(i, 0) < times(i - 1, 0)) return here + ": key times decrease at key " + std::to_string(i);
    if (x.interpolation == Channel::Cubic) {
      // Each key holds an in-tangent, the value and an out-tangent.
      if (values.rows() != 3 * n) return here + ": a CUBICSPLINE output needs 3 x " + std::to_string(n) + " elements";
      Eigen::MatrixXd v(n, values.cols());
      for (Eigen::Index i = 0; i < n; ++i) v.row(i) = values.row(3 * i + 1);
      values = v;
      if (!cubic_warned) warnings.push_back(where + ": CUBICSPLINE channels are sampled through their values, tangents ignored");
      cubic_warned = true;
    }
    if (values.rows() != n)
      return here + ": " + std::to_string(values.rows()) + " output values for " + std::to_string(n) + " key times";
    x.times = times.col(0);
    x.values = values;
    out.push_back(std::move(x));
  }
  return "";
}

}  // namespace

GltfMotionResult load_motion_gltf(const std::string& path, const GltfMotionOptions& options) {
  std::string bytes;
  if (!read_file_bytes(path, bytes)) {
    GltfMotionResult res;
    res.error = files::cannot_open_message(path);
    return res;
  }
  return load_motion_gltf_bytes(bytes, path, options);
}

GltfMotionResult load_motion_gltf_bytes(const std::string& bytes, const std::string& path,
                                        const GltfMotionOptions& options) {
  GltfMotionResult res;
  GltfScene scene;
  if (std::string e = read_gltf_scene_bytes(bytes, path, scene, res.warnings); !e.empty()) return res.error = e, res;
  const tinygltf::Model& m = scene.model;

  // The skin: the first one a mesh node uses, else the first one.
  int skin = m.skins.empty() ? -1 : 0;
  for (const tinygltf::Node& n : m.nodes)
    if (n.mesh >= 0 && n.skin >= 0 && n.skin < int(m.skins.size())) {
      skin = n.skin;
      break;
    }
  if (skin < 0) return res.error = path + ": no skin: a motion is read from the joints of a skin", res;
  SkinJoints joints;
  if (std::string e = match_skin_joints(scene, skin, options.joint_map, joints, res.warnings); !e.empty()) return res.error = e, res;
  const std::vector<int>& skin_nodes = m.skins[skin].joints;
  std::vector<Eigen::Matrix4d> bind(kMixamoJoints);
  for (int k = 0; k < kMixamoJoints; ++k)
    bind[k] = joints.bind[std::find(skin_nodes.begin(), skin_nodes.end(), joints.node_of[k]) - skin_nodes.begin()];

  if (options.animation < 0 || options.animation >= int(m.animations.size()))
    return res.error = path + ": has " + std::to_string(m.animations.size()) + " animation(s); animation " +
                       std::to_string(options.animation) + " does not exist",
           res;
  const tinygltf::Animation& anim = m.animations[options.animation];
  const std::string where = path + ": animation " + std::to_string(options.animation) +
                            (anim.name.empty() ? "" : " ('" + anim.name + "')");
  std::vector<Channel> channels;
  if (std::string e = read_channels(scene, anim, where, channels, res.warnings); !e.empty()) return res.error = e, res;
  if (channels.empty()) return res.error = where + " moves no node", res;

  // Frames: evenly spaced over the animation's time range, as many as its longest channel has keys.
  double t0 = INFINITY, t1 = -INFINITY;
  Eigen::Index keys = 1;
  for (const Channel& c : channels) {
    t0 = std::min(t0, c.times[0]);
    t1 = std::max(t1, c.times[c.times.size() - 1]);
    keys = std::max(keys, c.times.size());
  }
  const int T = t1 > t0 ? int(keys) : 1;
  const double dt = T > 1 ? (t1 - t0) / (T - 1) : 1.0 / 30.0;

  // The convention, from the bind pose (as to_rest_convention does for the character).
  Eigen::MatrixX3d B(kMixamoJoints, 3);
  for (int k = 0; k < kMixamoJoints; ++k) B.row(k) = bind[k].block<3, 1>(0, 3).transpose();
  const Eigen::Matrix3d C = convention_rotation(B);
  const Eigen::VectorXd heights = B * C.row(1).transpose();
  const double scale = heights.maxCoeff() - heights.minCoeff() < 10.0 ? 100.0 : 1.0;

  const Eigen::MatrixX3d rest = scale * B * C.transpose();
  Eigen::MatrixX3d offsets(kMixamoJoints, 3);
  for (int k = 0; k < kMixamoJoints; ++k)
    offsets.row(k) = rest.row(k) - (mixamo_parents()[k] >= 0 ? Eigen::RowVector3d(rest.row(mixamo_parents()[k])) : Eigen::RowVector3d::Zero());
  MixamoClip& clip = res.clip;
  clip.skeleton = make_mixamo_skeleton(offsets);
  clip.frame_time = dt;
  clip.Q.resize(Eigen::Index(T) * kMixamoJoints, 4);
  clip.root.resize(T, 3);
  Eigen::MatrixX3d world(Eigen::Index(T) * kMixamoJoints, 3);

  std::vector<Eigen::Matrix4d> inverse_bind(kMixamoJoints);
  for (int k = 0; k < kMixamoJoints; ++k) inverse_bind[k] = bind[k].inverse();  // once, not per frame
  std::vector<Trs> still(m.nodes.size());
  for (size_t n = 0; n < m.nodes.size(); ++n) still[n] = node_trs(m.nodes[n]);
  std::vector<Eigen::Matrix4d> local(m.nodes.size());
  double worst_scale = 0;
  for (int t = 0; t < T; ++t) {
    std::vector<Trs> trs = still;
    const double time = t0 + t * dt;
    for (const Channel& c : channels) {
      const Eigen::VectorXd v = c.at(time);
      if (c.path == Channel::Translation) trs[c.node].t = v;
      else if (c.path == Channel::Scale) trs[c.node].s = v;
      else trs[c.node].r = Eigen::Quaterniond(v[3], v[0], v[1], v[2]).normalized();
    }
    for (size_t n = 0; n < m.nodes.size(); ++n)
      local[n] = m.nodes[n].matrix.size() == 16 ? node_local(m.nodes[n]) : trs[n].matrix();
    const std::vector<Eigen::Matrix4d> global = global_transforms(scene, local);
    Matrix3dList R(kMixamoJoints);
    for (int k = 0; k < kMixamoJoints; ++k) {
      const Eigen::Matrix4d D = global[joints.node_of[k]] * inverse_bind[k];
      double off = 0;
      R[k] = C * nearest_rotation(D.block<3, 3>(0, 0), off) * C.transpose();
      worst_scale = std::max(worst_scale, off);
      world.row(Eigen::Index(t) * kMixamoJoints + k) = scale * (C * global[joints.node_of[k]].block<3, 1>(0, 3)).transpose();
    }
    for (int k = 0; k < kMixamoJoints; ++k) {
      const int p = mixamo_parents()[k];
      const Eigen::Matrix3d L = p >= 0 ? Eigen::Matrix3d(R[p].transpose() * R[k]) : R[k];
      clip.Q.row(Eigen::Index(t) * kMixamoJoints + k) = quat_to_row(matrix_to_quat(L)).transpose();
    }
    clip.root.row(t) = world.row(Eigen::Index(t) * kMixamoJoints);
    // Finite keys can still make no pose: a node scaled by 1e30 under another, a degenerate bind.
    for (int k = 0; k < kMixamoJoints; ++k) {
      const Eigen::Index row = Eigen::Index(t) * kMixamoJoints + k;
      if (!clip.Q.row(row).allFinite() || !world.row(row).allFinite())
        return res.error = where + ": frame " + std::to_string(t) + ": joint '" + m.nodes[joints.node_of[k]].name +
                           "' has no finite rotation or position (its transforms overflow or collapse)",
               res;
    }
  }
  if (worst_scale > 1e-3)
    res.warnings.push_back(where + ": joints are scaled (by up to " + std::to_string(worst_scale * 100) +
                           " %); only their rotations are kept");

  Matrix3dList R;
  Eigen::MatrixX3d P;
  forward_kinematics(clip.skeleton, clip.Q, clip.root, R, P);
  res.max_position_error = (P - world).rowwise().norm().maxCoeff();
  if (res.max_position_error > 1e-3 * std::max(1.0, rest.col(1).maxCoeff() - rest.col(1).minCoeff()))
    res.warnings.push_back(where + ": joint positions move by up to " + std::to_string(res.max_position_error) +
                           " cm on the 22-joint skeleton (extra joints between them move, or bones stretch)");
  return res;
}

}  // namespace geo
