#include "formats/file_formats.h"

#include <cctype>
#include <filesystem>

#include "files/extension.h"
#include "formats/bvh_file.h"
#include "formats/character_fbx.h"
#include "formats/character_gltf.h"
#include "formats/character_npz.h"
#include "formats/character_obj.h"
#include "formats/gltf_writer.h"
#include "formats/mixamo_reduction.h"
#include "formats/motion_fbx.h"
#include "formats/motion_gltf.h"
#include "geometry/rest_pose.h"

namespace geo {

using files::lower_extension;

namespace fs = std::filesystem;

namespace {

bool is_gltf(const std::string& e) { return e == ".glb" || e == ".gltf"; }
bool is_assimp(const std::string& e) { return e == ".fbx" || e == ".dae"; }

}  // namespace

bool is_character_file(const std::string& path) {
  const std::string e = lower_extension(path);
  return e == ".npz" || e == ".obj" || is_gltf(e) || is_assimp(e);
}

bool is_motion_file(const std::string& path) {
  const std::string e = lower_extension(path);
  return e == ".bvh" || is_gltf(e) || is_assimp(e);
}

CharacterLoadResult read_character_file(const std::string& path, const CharacterReadOptions& options) {
  const std::string ext = lower_extension(path);
  if (ext == ".npz") return load_character_npz(path);
  if (is_gltf(ext)) {
    GltfCharacterOptions o;
    o.convention = options.convention;
    o.joint_map = options.joint_map;
    return load_character_gltf(path, o);
  }
  if (is_assimp(ext)) {
    FbxCharacterOptions o;
    o.convention = options.convention;
    o.joint_map = options.joint_map;
    return load_character_fbx(path, o);
  }
  if (ext == ".obj") {
    ObjCharacterOptions o;
    o.convention = options.convention;
    const fs::path weights = fs::path(path).replace_extension(".weights");
    if (fs::exists(weights)) o.weights_path = weights.string();
    return load_character_obj(path, o);
  }
  CharacterLoadResult r;
  r.error = path + ": not a character file (expected .npz, .glb, .gltf, .obj or .fbx)";
  return r;
}

ClipReadResult read_clip_file(const std::string& path, const JointNameMap& joint_map) {
  const std::string ext = lower_extension(path);
  ClipReadResult out;
  if (is_gltf(ext)) {
    GltfMotionOptions o;
    o.joint_map = joint_map;
    const GltfMotionResult read = load_motion_gltf(path, o);
    if (!read.ok()) return out.error = read.error, out;
    out.warnings = read.warnings;
    out.clip = read.clip;
  } else {
    BvhReadResult read;
    if (ext == ".bvh") {
      read = read_bvh(path);
    } else {  // assimp's formats; one it cannot read says so in its error
      FbxMotionOptions o;
      o.joint_map = joint_map;
      read = read_fbx_motion(path, o);
    }
    if (!read.ok()) return out.error = read.error, out;
    MixamoReductionOptions ro;
    ro.name_map = joint_map;
    const MixamoReductionResult reduced = reduce_to_mixamo(read.bvh, path, ro);
    if (!reduced.ok()) return out.error = reduced.error, out;
    out.warnings = read.warnings;
    out.warnings.insert(out.warnings.end(), reduced.warnings.begin(), reduced.warnings.end());
    out.clip = reduced.clip;
  }
  // A clip recorded on an A-posed rig measures its rotations from that rest pose; the method's
  // characters are in the T-pose, so the clip is re-expressed from the T rest (world poses kept).
  const RestPoseChange change = t_pose_change(out.clip.skeleton);
  if (!change.active()) return out;
  out.warnings.push_back(path + ": the clip's rest pose is not a T-pose (an arm bone " +
                         std::to_string(change.max_angle_deg) + " degrees off); its rotations are re-expressed from the T-pose");
  out.clip = clip_to_t_pose(out.clip, change);
  return out;
}

std::string write_clip_file(const std::string& path, const Character& target, const MixamoClip& clip) {
  const std::string ext = lower_extension(path);
  if (ext == ".bvh") return write_bvh(path, make_bvh(clip.skeleton, clip.Q, clip.root, clip.frame_time));
  if (is_gltf(ext)) return write_gltf(path, target, &clip);
  return path + ": the output's extension must be .bvh, .glb or .gltf";
}

std::string file_joint_names(const std::string& path, std::vector<std::string>& names) {
  const std::string ext = lower_extension(path);
  if (ext == ".bvh") {
    const BvhReadResult r = read_bvh(path);
    if (!r.ok()) return r.error;
    for (const BvhJoint& j : r.bvh.joints) names.push_back(j.name);
    return "";
  }
  if (is_assimp(ext)) return fbx_node_names(path, names);
  if (is_gltf(ext)) return gltf_node_names(path, names);
  return path + ": no skeleton in this kind of file";
}

}  // namespace geo
