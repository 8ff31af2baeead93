#include "geometry/character_gltf.h"

#include <tiny_gltf.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

namespace geo {

namespace {

// Images are never needed: skip decoding them.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;
}

struct AccessorReader {
  const tinygltf::Model& m;
  const std::string& path;
  std::string error;

  // Reads accessor `index` as count x comps doubles (normalised integers scaled to [0, 1]).
  bool read(int index, const char* what, int want_type, Eigen::MatrixXd& out) {
    const std::string where = path + ": accessor " + std::to_string(index) + " (" + what + ")";
    if (index < 0 || index >= static_cast<int>(m.accessors.size())) return fail(where + " does not exist");
    const tinygltf::Accessor& a = m.accessors[index];
    if (a.type != want_type) return fail(where + " has type " + std::to_string(a.type) + ", expected " + std::to_string(want_type));
    const int comps = tinygltf::GetNumComponentsInType(a.type);
    const int csize = tinygltf::GetComponentSizeInBytes(a.componentType);
    if (comps <= 0 || csize <= 0) return fail(where + " has an unsupported component type");
    if (a.sparse.isSparse) return fail(where + " is sparse (not supported)");
    if (a.bufferView < 0) {  // all zeros
      if (a.count > 100000000) return fail(where + ": implausible count " + std::to_string(a.count));
      out.setZero(a.count, comps);
      return true;
    }
    if (a.bufferView >= static_cast<int>(m.bufferViews.size())) return fail(where + " refers to a missing bufferView");
    const tinygltf::BufferView& bv = m.bufferViews[a.bufferView];
    if (bv.buffer < 0 || bv.buffer >= static_cast<int>(m.buffers.size())) return fail(where + " refers to a missing buffer");
    const std::vector<unsigned char>& data = m.buffers[bv.buffer].data;
    // The specification bounds byteStride by 252; a larger one from a corrupt file could make
    // (count - 1) * stride below wrap around.
    if (bv.byteStride > 252) return fail(where + ": byteStride " + std::to_string(bv.byteStride) + " exceeds 252");
    const size_t stride = bv.byteStride ? bv.byteStride : static_cast<size_t>(comps * csize);
    const size_t start = bv.byteOffset + a.byteOffset;
    if (a.count > data.size() || bv.byteOffset > data.size() || a.byteOffset > data.size())
      return fail(where + ": " + std::to_string(a.count) + " elements run past the end of its buffer (truncated file?)");
    if (a.count > 0 && (start + (a.count - 1) * stride + comps * csize > data.size() ||
                        a.byteOffset + (a.count - 1) * stride + comps * csize > bv.byteLength))
      return fail(where + ": " + std::to_string(a.count) + " elements run past the end of its buffer (truncated file?)");
    out.setZero(a.count, comps);
    for (size_t i = 0; i < a.count; ++i)
      for (int k = 0; k < comps; ++k) {
        const unsigned char* p = data.data() + start + i * stride + k * csize;
        double v = 0;
        switch (a.componentType) {
          case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float f;
            std::memcpy(&f, p, 4);
            v = f;
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: v = *p / (a.normalized ? 255.0 : 1.0); break;
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t s;
            std::memcpy(&s, p, 2);
            v = s / (a.normalized ? 65535.0 : 1.0);
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t s;
            std::memcpy(&s, p, 4);
            v = s;
            break;
          }
          default: return fail(where + " has component type " + std::to_string(a.componentType) + ", not supported here");
        }
        if (!std::isfinite(v)) return fail(where + ": element " + std::to_string(i) + " is not finite");
        out(i, k) = v;
      }
    return true;
  }
  bool fail(const std::string& e) {
    error = e;
    return false;
  }
};

Eigen::Matrix4d node_local(const tinygltf::Node& n) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  if (n.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) M(r, c) = n.matrix[4 * c + r];  // column-major
    return M;
  }
  Eigen::Affine3d A = Eigen::Affine3d::Identity();
  if (n.translation.size() == 3) A.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
  if (n.rotation.size() == 4) A.rotate(Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]).normalized());
  if (n.scale.size() == 3) A.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
  return A.matrix();
}

}  // namespace

CharacterLoadResult load_character_gltf(const std::string& path, const GltfCharacterOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    CharacterLoadResult res;
    res.character.source = path;
    res.error = path + ": cannot open file";
    return res;
  }
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return load_character_gltf_bytes(bytes, path, options);
}

CharacterLoadResult load_character_gltf_bytes(const std::string& bytes, const std::string& path,
                                              const GltfCharacterOptions& options) {
  CharacterLoadResult res;
  Character& c = res.character;
  c.source = path;
  c.name = std::filesystem::path(path).stem().string();
  if (bytes.empty()) return res.error = path + ": empty file", res;
  // tinygltf takes the length as 32 bits.
  if (bytes.size() > 0xffffffffu) return res.error = path + ": larger than 4 GiB, which glTF cannot address", res;
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;

  tinygltf::Model m;
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image, nullptr);
  std::string err, warn;
  // External buffers (uri "x.bin") are resolved against the file's folder, as LoadASCIIFromFile does.
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const bool ok = binary ? loader.LoadBinaryFromMemory(&m, &err, &warn, data, static_cast<unsigned>(bytes.size()), base_dir)
                         : loader.LoadASCIIFromString(&m, &err, &warn, bytes.data(), static_cast<unsigned>(bytes.size()), base_dir);
  while (!err.empty() && err.back() == '\n') err.pop_back();
  if (!ok) return res.error = path + ": " + (err.empty() ? std::string("not a readable glTF file") : err), res;
  if (!warn.empty()) c.warnings.push_back(path + ": " + warn);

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
  const std::string skin_name = "skin " + std::to_string(skin) + (sk.name.empty() ? "" : " ('" + sk.name + "')");
  if (sk.joints.empty()) return res.error = path + ": " + skin_name + " has no joints", res;
  // tinygltf does not check node indices; every use of a joint below indexes m.nodes with it.
  for (size_t i = 0; i < sk.joints.size(); ++i)
    if (sk.joints[i] < 0 || sk.joints[i] >= static_cast<int>(m.nodes.size()))
      return res.error = path + ": " + skin_name + ": joint " + std::to_string(i) + " is node " +
                         std::to_string(sk.joints[i]) + ", which does not exist (the file has " +
                         std::to_string(m.nodes.size()) + " nodes)",
             res;

  // Node parents and global transforms.
  std::vector<int> parent(m.nodes.size(), -1);
  for (size_t n = 0; n < m.nodes.size(); ++n)
    for (int ch : m.nodes[n].children) {
      if (ch < 0 || ch >= static_cast<int>(m.nodes.size())) return res.error = path + ": node " + std::to_string(n) + " has a missing child", res;
      parent[ch] = static_cast<int>(n);
    }
  std::vector<Eigen::Matrix4d> global(m.nodes.size());
  std::vector<char> done(m.nodes.size(), 0);
  for (size_t n = 0; n < m.nodes.size(); ++n) {
    std::vector<int> chain;
    for (int k = static_cast<int>(n); k >= 0 && !done[k]; k = parent[k]) {
      chain.push_back(k);
      if (chain.size() > m.nodes.size()) return res.error = path + ": the node hierarchy has a cycle", res;
    }
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      const int k = *it;
      global[k] = parent[k] >= 0 ? Eigen::Matrix4d(global[parent[k]] * node_local(m.nodes[k])) : node_local(m.nodes[k]);
      done[k] = 1;
    }
  }

  // Skin joint -> 22 index, folding other joints into their nearest 22 ancestor.
  const auto& names = mixamo_joint_names();
  std::map<int, int> node22;  // node -> 22 index
  for (size_t n = 0; n < m.nodes.size(); ++n) {
    const std::string s = strip_joint_prefix(m.nodes[n].name);
    for (int k = 0; k < kMixamoJoints; ++k)
      if (s == names[k]) {
        if (std::find(sk.joints.begin(), sk.joints.end(), static_cast<int>(n)) == sk.joints.end()) continue;
        node22[static_cast<int>(n)] = k;
      }
  }
  std::vector<int> node_of(kMixamoJoints, -1);
  for (auto [n, k] : node22) {
    if (node_of[k] >= 0)
      return res.error = path + ": " + skin_name + ": nodes '" + m.nodes[node_of[k]].name + "' and '" + m.nodes[n].name +
                         "' both map to " + names[k],
             res;
    node_of[k] = n;
  }
  std::string missing;
  for (int k = 0; k < kMixamoJoints; ++k)
    if (node_of[k] < 0) missing += (missing.empty() ? "" : ", ") + names[k];
  if (!missing.empty())
    return res.error = path + ": " + skin_name + " lacks joint(s) " + missing +
                       " of the 22-joint Mixamo skeleton (matched by node name after stripping a 'mixamorig:' prefix)",
           res;
  std::vector<int> joint22(sk.joints.size(), -1);
  int folded = 0;
  for (size_t i = 0; i < sk.joints.size(); ++i) {
    int n = sk.joints[i];
    while (n >= 0 && !node22.count(n)) n = parent[n];
    if (n < 0)
      return res.error = path + ": " + skin_name + ": joint node '" + m.nodes[sk.joints[i]].name +
                         "' has no ancestor among the 22 joints",
             res;
    joint22[i] = node22[n];
    folded += n != sk.joints[i];
  }
  if (folded) c.warnings.push_back(path + ": weights of " + std::to_string(folded) + " extra skin joint(s) moved to their nearest of the 22 joints");

  // Bind pose.
  AccessorReader rd{m, path, {}};
  std::vector<Eigen::Matrix4d> bind(sk.joints.size());
  if (sk.inverseBindMatrices >= 0) {
    Eigen::MatrixXd ibm;
    if (!rd.read(sk.inverseBindMatrices, "inverseBindMatrices", TINYGLTF_TYPE_MAT4, ibm)) return res.error = rd.error, res;
    if (ibm.rows() != static_cast<Eigen::Index>(sk.joints.size()))
      return res.error = path + ": " + skin_name + " has " + std::to_string(sk.joints.size()) + " joints but " +
                         std::to_string(ibm.rows()) + " inverse bind matrices",
             res;
    for (size_t i = 0; i < sk.joints.size(); ++i) {
      Eigen::Matrix4d M;
      for (int col = 0; col < 4; ++col)
        for (int r = 0; r < 4; ++r) M(r, col) = ibm(i, 4 * col + r);
      if (std::abs(M.determinant()) < 1e-12)
        return res.error = path + ": " + skin_name + ": inverse bind matrix of joint '" + m.nodes[sk.joints[i]].name + "' is singular", res;
      bind[i] = M.inverse();
    }
  } else {
    for (size_t i = 0; i < sk.joints.size(); ++i) bind[i] = global[sk.joints[i]];
    c.warnings.push_back(path + ": " + skin_name + " has no inverse bind matrices; the node pose is taken as the rest pose");
  }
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

  to_rest_convention(c, options.convention, c.warnings);
  if (std::string e = finalize_character(c, options.check); !e.empty()) return res.error = e, res;
  res.warnings = c.warnings;
  return res;
}

}  // namespace geo
