#include "formats/gltf_scene.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "files/input_file.h"
#include "geometry/rotation.h"
#include "geometry/skeleton.h"

namespace geo {

namespace {

// Images are never needed: skip decoding them.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;
}

}  // namespace

bool read_file_bytes(const std::string& path, std::string& bytes) {
  std::ifstream in = files::open_input_file(path, std::ios::binary);
  if (!in) return false;
  bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

std::string read_gltf_scene(const std::string& path, GltfScene& scene, std::vector<std::string>& warnings) {
  std::string bytes;
  if (!read_file_bytes(path, bytes)) return files::cannot_open_message(path);
  return read_gltf_scene_bytes(bytes, path, scene, warnings);
}

std::string read_gltf_scene_bytes(const std::string& bytes, const std::string& path, GltfScene& scene,
                                  std::vector<std::string>& warnings) {
  scene.path = path;
  if (bytes.empty()) return path + ": empty file";
  // tinygltf takes the length as 32 bits.
  if (bytes.size() > 0xffffffffu) return path + ": larger than 4 GiB, which glTF cannot address";
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;

  tinygltf::Model& m = scene.model;
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image, nullptr);
  std::string err, warn;
  // External buffers (uri "x.bin") are resolved against the file's folder, as LoadASCIIFromFile does.
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const bool ok = binary ? loader.LoadBinaryFromMemory(&m, &err, &warn, data, static_cast<unsigned>(bytes.size()), base_dir)
                         : loader.LoadASCIIFromString(&m, &err, &warn, bytes.data(), static_cast<unsigned>(bytes.size()), base_dir);
  while (!err.empty() && err.back() == '\n') err.pop_back();
  if (!ok) return path + ": " + (err.empty() ? std::string("not a readable glTF file") : err);
  if (!warn.empty()) warnings.push_back(path + ": " + warn);

  const size_t N = m.nodes.size();
  scene.parent.assign(N, -1);
  for (size_t n = 0; n < N; ++n)
    for (int ch : m.nodes[n].children) {
      if (ch < 0 || ch >= static_cast<int>(N)) return path + ": node " + std::to_string(n) + " has a missing child";
      scene.parent[ch] = static_cast<int>(n);
    }
  scene.order.clear();
  std::vector<char> done(N, 0);
  for (size_t n = 0; n < N; ++n) {
    std::vector<int> chain;
    for (int k = static_cast<int>(n); k >= 0 && !done[k]; k = scene.parent[k]) {
      chain.push_back(k);
      if (chain.size() > N) return path + ": the node hierarchy has a cycle";
    }
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      scene.order.push_back(*it);
      done[*it] = 1;
    }
  }
  std::vector<Eigen::Matrix4d> local(N);
  for (size_t n = 0; n < N; ++n) local[n] = node_local(m.nodes[n]);
  scene.global = global_transforms(scene, local);
  return "";
}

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

std::vector<Eigen::Matrix4d> global_transforms(const GltfScene& scene, const std::vector<Eigen::Matrix4d>& local) {
  std::vector<Eigen::Matrix4d> global(local.size());
  for (int k : scene.order)
    global[k] = scene.parent[k] >= 0 ? Eigen::Matrix4d(global[scene.parent[k]] * local[k]) : local[k];
  return global;
}

bool AccessorReader::read(int index, const char* what, int want_type, Eigen::MatrixXd& out) {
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

bool AccessorReader::fail(const std::string& e) {
  error = e;
  return false;
}

std::string match_skin_joints(const GltfScene& scene, int skin, const JointNameMap& map, SkinJoints& out,
                              std::vector<std::string>& warnings) {
  const tinygltf::Model& m = scene.model;
  const std::string& path = scene.path;
  const tinygltf::Skin& sk = m.skins[skin];
  out.name = "skin " + std::to_string(skin) + (sk.name.empty() ? "" : " ('" + sk.name + "')");
  if (sk.joints.empty()) return path + ": " + out.name + " has no joints";
  // tinygltf does not check node indices; every use of a joint below indexes m.nodes with it.
  for (size_t i = 0; i < sk.joints.size(); ++i)
    if (sk.joints[i] < 0 || sk.joints[i] >= static_cast<int>(m.nodes.size()))
      return path + ": " + out.name + ": joint " + std::to_string(i) + " is node " + std::to_string(sk.joints[i]) +
             ", which does not exist (the file has " + std::to_string(m.nodes.size()) + " nodes)";
  const auto& names = mixamo_joint_names();
  out.node22.clear();
  for (size_t n = 0; n < m.nodes.size(); ++n) {
    const std::string s = mapped_joint_name(m.nodes[n].name, map);
    for (int k = 0; k < kMixamoJoints; ++k)
      if (s == names[k]) {
        if (std::find(sk.joints.begin(), sk.joints.end(), static_cast<int>(n)) == sk.joints.end()) continue;
        out.node22[static_cast<int>(n)] = k;
      }
  }
  out.node_of.assign(kMixamoJoints, -1);
  for (auto [n, k] : out.node22) {
    if (out.node_of[k] >= 0)
      return path + ": " + out.name + ": nodes '" + m.nodes[out.node_of[k]].name + "' and '" + m.nodes[n].name +
             "' both map to " + names[k];
    out.node_of[k] = n;
  }
  std::string missing;
  for (int k = 0; k < kMixamoJoints; ++k)
    if (out.node_of[k] < 0) missing += (missing.empty() ? "" : ", ") + names[k];
  if (!missing.empty())
    return path + ": " + out.name + " lacks joint(s) " + missing +
           " of the 22-joint Mixamo skeleton (matched by node name after stripping a 'mixamorig:' prefix)";

  out.bind.assign(sk.joints.size(), Eigen::Matrix4d::Identity());
  if (sk.inverseBindMatrices >= 0) {
    AccessorReader rd{m, path, {}};
    Eigen::MatrixXd ibm;
    if (!rd.read(sk.inverseBindMatrices, "inverseBindMatrices", TINYGLTF_TYPE_MAT4, ibm)) return rd.error;
    if (ibm.rows() != static_cast<Eigen::Index>(sk.joints.size()))
      return path + ": " + out.name + " has " + std::to_string(sk.joints.size()) + " joints but " +
             std::to_string(ibm.rows()) + " inverse bind matrices";
    for (size_t i = 0; i < sk.joints.size(); ++i) {
      Eigen::Matrix4d M;
      for (int col = 0; col < 4; ++col)
        for (int r = 0; r < 4; ++r) M(r, col) = ibm(i, 4 * col + r);
      const std::optional<Eigen::Matrix4d> bind = safe_inverse(M);
      if (!bind)
        return path + ": " + out.name + ": inverse bind matrix of joint '" + m.nodes[sk.joints[i]].name +
               "' is singular (it flattens at least one direction)";
      out.bind[i] = *bind;
    }
  } else {
    for (size_t i = 0; i < sk.joints.size(); ++i) out.bind[i] = scene.global[sk.joints[i]];
    warnings.push_back(path + ": " + out.name + " has no inverse bind matrices; the node pose is taken as the rest pose");
  }
  return "";
}

}  // namespace geo
