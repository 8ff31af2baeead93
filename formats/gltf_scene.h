// Pieces shared by the glTF character and motion loaders (character_gltf, motion_gltf): reading
// a file through tinygltf into a scene with its node hierarchy, typed accessor reads with bounds
// checks, and the matching of a skin's joint nodes to the 22 Mixamo joints. Internal to geometry/.
#pragma once

#include <tiny_gltf.h>

#include <Eigen/Core>

#include "formats/joint_map.h"

#include <map>
#include <string>
#include <vector>

namespace geo {

struct GltfScene {
  std::string path;
  tinygltf::Model model;
  std::vector<int> parent;              // per node; -1 for a root
  std::vector<int> order;               // every node, each after its parent
  std::vector<Eigen::Matrix4d> global;  // per node: the global transform of the nodes' own TRS
};

// Reads .glb or .gltf (by the file's first bytes); "" or an error naming the file.
std::string read_gltf_scene(const std::string& path, GltfScene& scene, std::vector<std::string>& warnings);
// The same from the file's bytes in memory (the fuzz targets' way in); `path` names the file in
// messages, and its folder is where external buffers ("uri": "NAME.bin") are looked for.
std::string read_gltf_scene_bytes(const std::string& bytes, const std::string& path, GltfScene& scene,
                                  std::vector<std::string>& warnings);
// A whole file into `bytes`; false when it cannot be opened.
bool read_file_bytes(const std::string& path, std::string& bytes);

// A node's local transform from its matrix, or its translation, rotation and scale.
Eigen::Matrix4d node_local(const tinygltf::Node& n);
// Global transforms from per-node local ones, in scene.order.
std::vector<Eigen::Matrix4d> global_transforms(const GltfScene& scene, const std::vector<Eigen::Matrix4d>& local);

// Reads accessors as count x components doubles (normalised integers scaled to [0, 1]); refuses
// sparse accessors, out-of-range views and non-finite values, naming the accessor.
struct AccessorReader {
  const tinygltf::Model& m;
  const std::string& path;
  std::string error;
  bool read(int index, const char* what, int want_type, Eigen::MatrixXd& out);
  bool fail(const std::string& e);
};

// A skin's joints matched to the 22 by node name (joint_map.h's mapped_joint_name: the map, else
// the name after strip_joint_prefix).
struct SkinJoints {
  std::string name;                   // "skin 0 ('Armature')", for messages
  std::map<int, int> node22;          // node -> index among the 22, for the skin joints that are
  std::vector<int> node_of;           // 22: the node of each joint
  std::vector<Eigen::Matrix4d> bind;  // per skin joint: its global bind transform
};
// "" or an error (a missing or doubled joint, a singular inverse bind matrix). Without inverse
// bind matrices the nodes' own global transforms are the bind pose (with a warning).
std::string match_skin_joints(const GltfScene& scene, int skin, const JointNameMap& map, SkinJoints& out,
                              std::vector<std::string>& warnings);

}  // namespace geo
