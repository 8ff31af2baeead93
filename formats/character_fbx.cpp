#include "formats/character_fbx.h"

#include "formats/assimp_scene.h"

#include <assimp/scene.h>

#include <Eigen/LU>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <unordered_map>

namespace geo {

namespace {

// Welding key: a face corner's position and its (bone, weight) list, bit for bit.
std::string corner_key(const aiVector3D& p, const std::vector<std::pair<int, float>>& w) {
  std::string k(sizeof(float) * 3 + w.size() * (sizeof(int) + sizeof(float)), '\0');
  char* out = k.data();
  const float xyz[3] = {p.x, p.y, p.z};
  std::memcpy(out, xyz, sizeof xyz);
  out += sizeof xyz;
  for (const auto& [b, x] : w) {
    std::memcpy(out, &b, sizeof b);
    std::memcpy(out + sizeof b, &x, sizeof x);
    out += sizeof b + sizeof x;
  }
  return k;
}

}  // namespace

namespace {
CharacterLoadResult load_character_fbx_from(const std::string& path, const std::string* bytes,
                                            const FbxCharacterOptions& options) {
  CharacterLoadResult res;
  Character& c = res.character;
  c.source = path;
  c.name = std::filesystem::path(path).stem().string();
  AssimpFile f;
  if (std::string e = read_assimp_file(path, f, bytes); !e.empty()) return res.error = e, res;
  const aiScene* s = f.scene;

  // Skinned meshes and the nodes that hold them.
  std::vector<std::pair<int, const aiMesh*>> skinned;  // (node, mesh)
  int meshes = 0, unskinned = 0;
  for (size_t n = 0; n < f.nodes.size(); ++n)
    for (unsigned i = 0; i < f.nodes[n].node->mNumMeshes; ++i) {
      const unsigned mi = f.nodes[n].node->mMeshes[i];
      if (mi >= s->mNumMeshes) return res.error = path + ": node '" + f.nodes[n].name + "' refers to a missing mesh", res;
      const aiMesh* m = s->mMeshes[mi];
      if (!(m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
      ++meshes;
      if (m->mNumBones == 0) ++unskinned;
      else skinned.emplace_back(int(n), m);
    }
  if (meshes == 0) return res.error = path + ": no triangle mesh in the file: a character needs a skinned mesh", res;
  if (skinned.empty())
    return res.error = path + ": no skinned mesh (" + std::to_string(meshes) +
                       " mesh(es), none with bones): a character needs a skin and a skeleton",
           res;
  if (unskinned) c.warnings.push_back(path + ": " + std::to_string(unskinned) + " mesh(es) without bones left out");

  std::vector<Eigen::Matrix4d> bind;
  if (std::string e = bind_pose(f, bind); !e.empty()) return res.error = e, res;

  // The 22 joints among the nodes.
  std::vector<std::string> names;
  std::vector<int> parents;
  for (const AssimpNode& n : f.nodes) names.push_back(n.name), parents.push_back(n.parent);
  const JointMatch match = match_mixamo_joints(names, parents, options.joint_map, path);
  if (!match.ok()) return res.error = match.error, res;
  if (!match.guessed.empty())
    c.warnings.push_back(path + ": joint names taken as " + match.guessed +
                         " names (a guessed joint map; `meshret inspect` prints it to save and edit)");

  for (int k = 0; k < kMixamoJoints; ++k) c.file_joint_names.push_back(names[size_t(match.joint_of[size_t(k)])]);
  // Rest joints: the bind pose (a joint without a bone of its own rides on its nearest bone
  // ancestor).
  Eigen::MatrixX3d P(kMixamoJoints, 3);
  for (int k = 0; k < kMixamoJoints; ++k)
    P.row(k) = bind[size_t(match.joint_of[size_t(k)])].block<3, 1>(0, 3).transpose();

  // Bone -> 22 index: the bone's node or its nearest ancestor among the 22.
  auto joint22_of_node = [&](int n) {
    while (n >= 0 && match.kept[size_t(n)] < 0) n = f.nodes[size_t(n)].parent;
    return n >= 0 ? match.kept[size_t(n)] : -1;
  };
  int folded = 0;
  std::vector<Eigen::RowVector3d> V;
  std::vector<Eigen::RowVectorXd> W;
  std::vector<Eigen::Vector3i> F;
  for (const auto& [node, m] : skinned) {
    const std::string where = path + ": mesh '" + std::string(m->mName.C_Str()) + "'";
    std::vector<std::vector<std::pair<int, float>>> w(m->mNumVertices);
    for (unsigned b = 0; b < m->mNumBones; ++b) {
      const aiBone* bone = m->mBones[b];
      const int bn = f.find(bone->mName.C_Str());
      const int k = joint22_of_node(bn);
      if (k < 0)
        return res.error = where + ": bone '" + bone->mName.C_Str() + "' has no ancestor among the 22 joints", res;
      folded += match.kept[size_t(bn)] < 0 && bone->mNumWeights > 0;
      for (unsigned i = 0; i < bone->mNumWeights; ++i) {
        const aiVertexWeight& vw = bone->mWeights[i];
        if (vw.mVertexId >= m->mNumVertices)
          return res.error = where + ": bone '" + bone->mName.C_Str() + "' weights vertex " +
                             std::to_string(vw.mVertexId) + " of " + std::to_string(m->mNumVertices),
                 res;
        if (!(vw.mWeight >= 0) || !std::isfinite(vw.mWeight))
          return res.error = where + ": bone '" + bone->mName.C_Str() + "' has weight " + std::to_string(vw.mWeight) +
                             " on vertex " + std::to_string(vw.mVertexId),
                 res;
        if (vw.mWeight > 0) w[vw.mVertexId].emplace_back(int(b), vw.mWeight);
      }
    }
    const Eigen::Matrix4d G = f.nodes[size_t(node)].global;
    std::unordered_map<std::string, int> welded;
    std::vector<int> index(m->mNumVertices);
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      std::sort(w[v].begin(), w[v].end());
      const auto [it, fresh] = welded.emplace(corner_key(m->mVertices[v], w[v]), int(V.size()));
      index[v] = it->second;
      if (!fresh) continue;
      const aiVector3D& p = m->mVertices[v];
      const Eigen::Vector4d x = G * Eigen::Vector4d(p.x, p.y, p.z, 1.0);
      if (!x.allFinite()) return res.error = where + ": vertex " + std::to_string(v) + " is not finite", res;
      V.push_back(x.head<3>().transpose());
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(kMixamoJoints);
      for (const auto& [b, x2] : w[v]) row[joint22_of_node(f.find(m->mBones[b]->mName.C_Str()))] += x2;
      W.push_back(row);
    }
    for (unsigned t = 0; t < m->mNumFaces; ++t) {
      const aiFace& face = m->mFaces[t];
      if (face.mNumIndices != 3) continue;  // points and lines of a mixed mesh
      Eigen::Vector3i tri;
      for (int k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= m->mNumVertices)
          return res.error = where + ": triangle " + std::to_string(t) + " refers to vertex " +
                             std::to_string(face.mIndices[k]) + " of " + std::to_string(m->mNumVertices),
                 res;
        tri[k] = index[face.mIndices[k]];
      }
      F.push_back(tri);
    }
  }
  if (V.empty() || F.empty()) return res.error = path + ": the skinned meshes hold no triangles", res;
  if (folded)
    c.warnings.push_back(path + ": weights of " + std::to_string(folded) +
                         " extra bone(s) moved to their nearest of the 22 joints");

  // File units and axes, unless overridden.
  const ConventionOptions& co = options.convention;
  const bool use_axes = co.up.empty() && co.forward.empty();
  const double unit = co.unit_scale > 0 ? co.unit_scale : f.unit_cm;
  Eigen::Matrix3d A = use_axes ? f.axes : Eigen::Matrix3d::Identity();
  if (unit > 0) A *= unit;
  c.V.resize(Eigen::Index(V.size()), 3);
  c.W.resize(Eigen::Index(V.size()), kMixamoJoints);
  for (size_t i = 0; i < V.size(); ++i) {
    c.V.row(Eigen::Index(i)) = V[i] * A.transpose();
    c.W.row(Eigen::Index(i)) = W[i];
  }
  c.F.resize(Eigen::Index(F.size()), 3);
  for (size_t i = 0; i < F.size(); ++i) c.F.row(Eigen::Index(i)) = F[i].transpose();
  P = (P * A.transpose()).eval();
  Eigen::MatrixX3d offsets(kMixamoJoints, 3);
  for (int k = 0; k < kMixamoJoints; ++k) {
    const int p = mixamo_parents()[size_t(k)];
    offsets.row(k) = P.row(k) - (p >= 0 ? Eigen::RowVector3d(P.row(p)) : Eigen::RowVector3d::Zero());
  }
  c.skeleton = make_mixamo_skeleton(offsets);

  ConventionOptions conv = co;
  if (unit > 0) conv.unit_scale = 1.0;  // already in cm
  to_rest_convention(c, conv, c.warnings);
  // The convention's own note ends with the units it was given (1 cm per unit: converted above).
  const std::string axes_note = unit > 0 ? c.assumed.substr(0, c.assumed.find("; ")) : c.assumed;
  c.assumed = describe_units_and_axes(f, unit, use_axes) + "; checked on the skeleton: " + axes_note;
  if (options.convention.t_pose) to_t_pose(c, c.warnings);
  if (std::string e = finalize_character(c, options.check); !e.empty()) return res.error = e, res;
  res.warnings = c.warnings;
  return res;
}

}  // namespace

CharacterLoadResult load_character_fbx(const std::string& path, const FbxCharacterOptions& options) {
  return load_character_fbx_from(path, nullptr, options);
}

CharacterLoadResult load_character_fbx_bytes(const std::string& bytes, const std::string& path,
                                             const FbxCharacterOptions& options) {
  return load_character_fbx_from(path, &bytes, options);
}

std::string fbx_node_names(const std::string& path, std::vector<std::string>& names) {
  AssimpFile f;
  if (std::string e = read_assimp_file(path, f); !e.empty()) return e;
  names.clear();
  for (const AssimpNode& n : f.nodes) names.push_back(n.name);
  return {};
}

}  // namespace geo
