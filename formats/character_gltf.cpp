#include "formats/character_gltf.h"

#include <cmath>
#include <filesystem>
#include <map>

#include "formats/gltf_scene.h"
#include "files/input_file.h"

namespace geo {

CharacterLoadResult load_character_gltf(const std::string& path, const GltfCharacterOptions& options) {
  std::string bytes;
  if (!read_file_bytes(path, bytes)) {
    CharacterLoadResult res;
    res.character.source = path;
    res.error = files::cannot_open_message(path);
    return res;
  }
  return load_character_gltf_bytes(bytes, path, options);
}

std::string gltf_node_names(const std::string& path, std::vector<std::string>& names) {
  GltfScene scene;
  std::vector<std::string> warnings;
  if (std::string e = read_gltf_scene(path, scene, warnings); !e.empty()) return e;
  names.clear();
  for (const tinygltf::Node& n : scene.model.nodes) names.push_back(n.name);
  return "";
}

CharacterLoadResult load_character_gltf_bytes(const std::string& bytes, const std::string& path,
                                              const GltfCharacterOptions& options) {
  CharacterLoadResult res;
  Character& c = res.character;
  c.source = path;
  c.name = std::filesystem::path(path).stem().string();
  GltfScene scene;
  if (std::string e = read_gltf_scene_bytes(bytes, path, scene, c.warnings); !e.empty()) return res.error = e, res;
  const tinygltf::Model& m = scene.model;

  // The skin and its mesh nodes.
  int skin = -1;
  std::vector<int> mesh_nodes;
  for (size_t n = 0; n < m.nodes.size(); ++n)
    if (m.nodes[n].mesh >= 0 && m.nodes[n].skin >= 0) {
      if (skin < 0) skin = m.nodes[n].skin;
      if (m.nodes[n].skin == skin) mesh_nodes.push_back(static_cast<int>(n));
      else c.warnings.push_back(path + ": node '" + m.nodes[n].name + "' uses another skin; ignored");
    }
  if (skin < 0)
    return res.error = path + ": no skinned mesh (no node has both a mesh and a skin): a character needs a skin", res;
  if (skin >= static_cast<int>(m.skins.size())) return res.error = path + ": node refers to missing skin " + std::to_string(skin), res;
  const tinygltf::Skin& sk = m.skins[skin];
  SkinJoints joints;
  if (std::string e = match_skin_joints(scene, skin, options.joint_map, joints, c.warnings); !e.empty())
    return res.error = e, res;
  const std::string& skin_name = joints.name;
  const std::map<int, int>& node22 = joints.node22;
  const std::vector<int>& parent = scene.parent;

  // Skin joint -> 22 index, folding other joints into their nearest 22 ancestor.
  for (int k = 0; k < kMixamoJoints; ++k) c.file_joint_names.push_back(m.nodes[size_t(joints.node_of[k])].name);
  std::vector<int> joint22(sk.joints.size(), -1);
  int folded = 0;
  for (size_t i = 0; i < sk.joints.size(); ++i) {
    int n = sk.joints[i];
    while (n >= 0 && !node22.count(n)) n = parent[n];
    if (n < 0)
      return res.error = path + ": " + skin_name + ": joint node '" + m.nodes[sk.joints[i]].name +
                         "' has no ancestor among the 22 joints",
             res;
    joint22[i] = node22.at(n);
    folded += n != sk.joints[i];
  }
  if (folded) c.warnings.push_back(path + ": weights of " + std::to_string(folded) + " extra skin joint(s) moved to their nearest of the 22 joints");

  // Bind pose.
  AccessorReader rd{m, path, {}};
  const std::vector<Eigen::Matrix4d>& bind = joints.bind;
  Eigen::MatrixX3d P(kMixamoJoints, 3);
  for (size_t i = 0; i < sk.joints.size(); ++i) {
    const auto it = node22.find(sk.joints[i]);
    if (it != node22.end()) P.row(it->second) = bind[i].block<3, 1>(0, 3).transpose();
  }
  Eigen::MatrixX3d offsets(kMixamoJoints, 3);
  for (int k = 0; k < kMixamoJoints; ++k)
    offsets.row(k) = P.row(k) - (mixamo_parents()[k] >= 0 ? Eigen::RowVector3d(P.row(mixamo_parents()[k])) : Eigen::RowVector3d::Zero());
  c.skeleton = make_mixamo_skeleton(offsets);

  // Geometry and weights of every primitive of every skinned mesh node.
  std::vector<Eigen::RowVector3d> V;
  std::vector<Eigen::RowVectorXd> W;
  std::vector<Eigen::Vector3i> F;
  for (int node : mesh_nodes) {
    const int mi = m.nodes[node].mesh;
    if (mi >= static_cast<int>(m.meshes.size())) return res.error = path + ": node '" + m.nodes[node].name + "' refers to a missing mesh", res;
    const tinygltf::Mesh& mesh = m.meshes[mi];
    for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
      const tinygltf::Primitive& prim = mesh.primitives[pi];
      const std::string where = path + ": mesh '" + mesh.name + "' primitive " + std::to_string(pi);
      if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) {
        c.warnings.push_back(where + " is not made of triangles (mode " + std::to_string(prim.mode) + "); skipped");
        continue;
      }
      auto pos = prim.attributes.find("POSITION");
      if (pos == prim.attributes.end()) return res.error = where + " has no POSITION", res;
      Eigen::MatrixXd X;
      if (!rd.read(pos->second, "POSITION", TINYGLTF_TYPE_VEC3, X)) return res.error = rd.error, res;
      Eigen::MatrixXd w = Eigen::MatrixXd::Zero(X.rows(), kMixamoJoints);
      int sets = 0;
      for (int s = 0;; ++s) {
        auto ja = prim.attributes.find("JOINTS_" + std::to_string(s));
        auto wa = prim.attributes.find("WEIGHTS_" + std::to_string(s));
        if (ja == prim.attributes.end() || wa == prim.attributes.end()) break;
        Eigen::MatrixXd J, Wt;
        if (!rd.read(ja->second, "JOINTS", TINYGLTF_TYPE_VEC4, J) || !rd.read(wa->second, "WEIGHTS", TINYGLTF_TYPE_VEC4, Wt))
          return res.error = rd.error, res;
        if (J.rows() != X.rows() || Wt.rows() != X.rows())
          return res.error = where + ": JOINTS_" + std::to_string(s) + "/WEIGHTS_" + std::to_string(s) + " have " +
                             std::to_string(J.rows()) + "/" + std::to_string(Wt.rows()) + " entries for " +
                             std::to_string(X.rows()) + " vertices",
                 res;
        for (Eigen::Index v = 0; v < X.rows(); ++v)
          for (int k = 0; k < 4; ++k) {
            if (Wt(v, k) == 0) continue;
            const double ji = J(v, k);
            if (ji < 0 || ji >= static_cast<double>(sk.joints.size()))
              return res.error = where + ": vertex " + std::to_string(v) + " refers to skin joint " + std::to_string(ji) +
                                 ", out of range 0.." + std::to_string(sk.joints.size() - 1),
                     res;
            if (Wt(v, k) < 0) return res.error = where + ": vertex " + std::to_string(v) + " has a negative weight", res;
            w(v, joint22[static_cast<size_t>(ji)]) += Wt(v, k);
          }
        ++sets;
      }
      if (sets == 0) return res.error = where + " has no JOINTS_0/WEIGHTS_0: it is not skinned", res;
      const int base = static_cast<int>(V.size());
      for (Eigen::Index v = 0; v < X.rows(); ++v) {
        V.push_back(X.row(v));
        W.push_back(w.row(v));
      }
      if (prim.indices >= 0) {
        // The specification allows unsigned integers only; a float index (1e28, -1, 0.5) has no
        // vertex to name.
        if (prim.indices < static_cast<int>(m.accessors.size())) {
          const int type = m.accessors[prim.indices].componentType;
          if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
              type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            return res.error = where + ": indices accessor " + std::to_string(prim.indices) + " has component type " +
                               std::to_string(type) + "; glTF indices are unsigned integers (5121, 5123 or 5125)",
                   res;
        }
        Eigen::MatrixXd I;
        if (!rd.read(prim.indices, "indices", TINYGLTF_TYPE_SCALAR, I)) return res.error = rd.error, res;
        if (I.rows() % 3) return res.error = where + ": " + std::to_string(I.rows()) + " indices is not a multiple of 3", res;
        for (Eigen::Index t = 0; t + 2 < I.rows(); t += 3) {
          Eigen::Vector3i f;
          for (int k = 0; k < 3; ++k) {
            if (I(t + k, 0) >= static_cast<double>(X.rows()))
              return res.error = where + ": triangle " + std::to_string(t / 3) + " refers to vertex " +
                                 std::to_string(static_cast<long>(I(t + k, 0))) + ", out of range 0.." +
                                 std::to_string(X.rows() - 1),
                     res;
            f[k] = base + static_cast<int>(I(t + k, 0));
          }
          F.push_back(f);
        }
      } else {
        for (int t = 0; t + 2 < X.rows(); t += 3) F.emplace_back(base + t, base + t + 1, base + t + 2);
      }
    }
  }
  if (V.empty() || F.empty()) return res.error = path + ": the skinned meshes hold no triangles", res;
  c.V.resize(V.size(), 3);
  c.W.resize(V.size(), kMixamoJoints);
  for (size_t i = 0; i < V.size(); ++i) {
    c.V.row(i) = V[i];
    c.W.row(i) = W[i];
  }
  c.F.resize(F.size(), 3);
  for (size_t i = 0; i < F.size(); ++i) c.F.row(i) = F[i].transpose();

  ConventionOptions convention = options.convention;
  convention.format_in_metres = true;  // glTF's unit, by its specification
  to_rest_convention(c, convention, c.warnings);
  if (options.convention.t_pose) to_t_pose(c, c.warnings);
  if (std::string e = finalize_character(c, options.check); !e.empty()) return res.error = e, res;
  res.warnings = c.warnings;
  return res;
}

}  // namespace geo
