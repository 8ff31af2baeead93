// The synthetic test character as a glTF model (tinygltf), for the glTF loader tests.
#pragma once

#include "geometry/character.h"
#include "geometry/skeleton.h"

#include "test_util.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cstring>

namespace geo_test {
using namespace geo;
template <class T>
inline int add_accessor(tinygltf::Model& m, const std::vector<T>& data, int comp, int type, size_t count) {
  tinygltf::Buffer& b = m.buffers[0];
  while (b.data.size() % 4) b.data.push_back(0);
  const size_t off = b.data.size();
  b.data.resize(off + data.size() * sizeof(T));
  std::memcpy(b.data.data() + off, data.data(), data.size() * sizeof(T));
  tinygltf::BufferView bv;
  bv.buffer = 0;
  bv.byteOffset = off;
  bv.byteLength = data.size() * sizeof(T);
  m.bufferViews.push_back(bv);
  tinygltf::Accessor a;
  a.bufferView = static_cast<int>(m.bufferViews.size()) - 1;
  a.componentType = comp;
  a.type = type;
  a.count = count;
  if (type == TINYGLTF_TYPE_VEC3) {  // POSITION needs min/max
    a.minValues = {1e30, 1e30, 1e30};
    a.maxValues = {-1e30, -1e30, -1e30};
    for (size_t i = 0; i < count; ++i)
      for (int k = 0; k < 3; ++k) {
        a.minValues[k] = std::min<double>(a.minValues[k], data[3 * i + k]);
        a.maxValues[k] = std::max<double>(a.maxValues[k], data[3 * i + k]);
      }
  }
  m.accessors.push_back(a);
  return static_cast<int>(m.accessors.size()) - 1;
}

// The synthetic character as a glTF model in metres, joints named "mixamorig:<name>", plus one
// finger node under LeftHand that takes half of the hand's weight.
// R rotates the whole character (e.g. into Blender's Z-up frame) before it is written.
inline tinygltf::Model synth_model(const Character& c0, bool with_skin = true,
                                   const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Character c = c0;
  c.V = (c0.V * R.transpose()).eval();
  c.skeleton.offsets = (c0.skeleton.offsets * R.transpose()).eval();
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.buffers.resize(1);
  const double s = 0.01;
  const Eigen::MatrixX3d P = rest_joint_positions(c.skeleton) * s;
  for (int j = 0; j < kMixamoJoints; ++j) {
    tinygltf::Node n;
    n.name = "mixamorig:" + mixamo_joint_names()[j];
    const Eigen::RowVector3d o = c.skeleton.offsets.row(j) * s;
    n.translation = {o(0), o(1), o(2)};
    m.nodes.push_back(n);
  }
  for (int j = 1; j < kMixamoJoints; ++j) m.nodes[mixamo_parents()[j]].children.push_back(j);
  tinygltf::Node finger;
  finger.name = "mixamorig:LeftHandIndex1";
  const Eigen::Vector3d fo = R * Eigen::Vector3d(0.08, 0, 0);
  finger.translation = {fo.x(), fo.y(), fo.z()};
  m.nodes.push_back(finger);
  m.nodes[LeftHand].children.push_back(22);
  std::vector<float> pos;
  for (Eigen::Index v = 0; v < c.V.rows(); ++v)
    for (int k = 0; k < 3; ++k) pos.push_back(static_cast<float>(c.V(v, k) * s));
  std::vector<uint16_t> joints;
  std::vector<float> weights;
  for (Eigen::Index v = 0; v < c.V.rows(); ++v) {
    std::vector<std::pair<double, int>> w;
    for (int j = 0; j < kMixamoJoints; ++j)
      if (c.W(v, j) > 0) w.push_back({c.W(v, j), j});
    std::sort(w.rbegin(), w.rend());
    w.resize(std::min<size_t>(w.size(), 3));
    // Split LeftHand's weight with the finger.
    for (auto& [wt, j] : w)
      if (j == LeftHand) {
        wt *= 0.5;
        w.push_back({wt, 22});
        break;
      }
    while (w.size() < 4) w.push_back({0.0, 0});
    for (int k = 0; k < 4; ++k) {
      joints.push_back(static_cast<uint16_t>(w[k].second));
      weights.push_back(static_cast<float>(w[k].first));
    }
  }
  std::vector<uint32_t> idx;
  for (Eigen::Index f = 0; f < c.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) idx.push_back(static_cast<uint32_t>(c.F(f, k)));
  std::vector<float> ibm;
  for (int j = 0; j <= kMixamoJoints; ++j) {
    Eigen::Vector3d p = j < kMixamoJoints ? Eigen::Vector3d(P.row(j).transpose())
                                          : Eigen::Vector3d(P.row(LeftHand).transpose() + fo);
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.block<3, 1>(0, 3) = -p;
    for (int col = 0; col < 4; ++col)
      for (int r = 0; r < 4; ++r) ibm.push_back(static_cast<float>(M(r, col)));
  }
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.attributes["POSITION"] = add_accessor(m, pos, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, c.V.rows());
  if (with_skin) {
    prim.attributes["JOINTS_0"] =
        add_accessor(m, joints, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, c.V.rows());
    prim.attributes["WEIGHTS_0"] = add_accessor(m, weights, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, c.V.rows());
  }
  prim.indices = add_accessor(m, idx, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, idx.size());
  tinygltf::Mesh mesh;
  mesh.name = "body";
  mesh.primitives.push_back(prim);
  m.meshes.push_back(mesh);
  tinygltf::Node body;
  body.name = "Body";
  body.mesh = 0;
  if (with_skin) {
    tinygltf::Skin skin;
    for (int j = 0; j <= kMixamoJoints; ++j) skin.joints.push_back(j);
    skin.inverseBindMatrices = add_accessor(m, ibm, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_MAT4, kMixamoJoints + 1);
    m.skins.push_back(skin);
    body.skin = 0;
  }
  m.nodes.push_back(body);
  tinygltf::Scene scene;
  scene.nodes = {0, static_cast<int>(m.nodes.size()) - 1};
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  return m;
}

inline std::string write_model(const tinygltf::Model& m, const std::string& name, bool binary) {
  const std::string p = geo_test::tmp_path(name);
  tinygltf::TinyGLTF w;
  REQUIRE(w.WriteGltfSceneToFile(&m, p, true, true, false, binary));
  return p;
}

}  // namespace geo_test
