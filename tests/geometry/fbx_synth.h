// The synthetic test character (and optionally a clip on it) as an FBX file written by assimp's
// own exporter (Assimp::Exporter, format "fbx": binary FBX 7.5), for the FBX loader tests.
//
// The file is built the way real rigs are, not the way a BVH is: every joint node carries a
// random rest orientation (so a node's local rotation in the rest pose is not the identity and
// the loader must measure rotations against the bind pose), the skin's bone offset matrices are
// the inverse bind transforms, and a finger and a HeadTop_End leaf hang under the 22 joints
// (the finger takes half of LeftHand's weight).
#pragma once

#include "geometry/character.h"
#include "geometry/forward_kinematics.h"
#include "geometry/mixamo_clip.h"
#include "geometry/rotation.h"
#include "geometry/skeleton.h"

#include "test_util.h"

#include <assimp/Exporter.hpp>
#include <assimp/scene.h>

#include <Eigen/Geometry>

#include <random>
#include <string>
#include <vector>

namespace geo_test {

struct FbxSynthOptions {
  std::string prefix = "mixamorig:";
  bool skin = true;               // a mesh with bones; false: a skeleton and its animation only
  bool mesh_without_bones = false;  // a mesh but no skin (the "no skeleton/skin" bad input)
  double unit_scale_factor = 1.0;  // written as UnitScaleFactor: cm per file unit
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // applied to the whole character
  int up_axis = 1, up_sign = 1, front_axis = 2, front_sign = 1, coord_axis = 0, coord_sign = 1;
  bool rest_orientations = true;  // random rest orientations of the joint nodes
  const geo::MixamoClip* clip = nullptr;  // the animation (on the character's offsets)
  double fps = 30;
  std::map<std::string, std::string> rename;  // 22 name -> name written (for joint-map tests)
  // "fbxa" (ASCII FBX 7.5) by default: assimp 5.2's binary writer ("fbx") leaves out the null
  // records that close nested nodes (assimp issue 4686), so no reader, assimp's included, can
  // read what it writes ("FBX-Tokenize ... block offset is out of range").
  std::string format = "fbxa";
  int time_mode = 6;  // FBX TimeMode 6: 30 fps (assimp writes key times in seconds)
};

namespace fbx_detail {
inline aiMatrix4x4 to_ai(const Eigen::Matrix4d& M) {
  aiMatrix4x4 a;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a[r][c] = ai_real(M(r, c));
  return a;
}
inline Eigen::Matrix4d rigid(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = R;
  M.topRightCorner<3, 1>() = p;
  return M;
}
}  // namespace fbx_detail

// Owns the scene; the caller deletes it (aiScene's destructor frees everything it points to).
inline aiScene* synth_fbx_scene(const geo::Character& c, const FbxSynthOptions& o) {
  using namespace geo;
  using fbx_detail::rigid;
  using fbx_detail::to_ai;
  const double s = 1.0 / o.unit_scale_factor;  // cm -> file units
  const Eigen::Matrix3d A = o.axes;
  const auto& names = mixamo_joint_names();
  auto name_of = [&](int k) {
    auto it = o.rename.find(names[k]);
    return it != o.rename.end() ? it->second : o.prefix + names[k];
  };
  // Joints: the 22, then a finger under LeftHand and HeadTop_End under Head.
  struct Joint {
    std::string name;
    int parent;
    Eigen::Vector3d rest;  // world, cm, our axes
  };
  std::vector<Joint> js;
  const Eigen::MatrixX3d P = rest_joint_positions(c.skeleton);
  for (int k = 0; k < kMixamoJoints; ++k) js.push_back({name_of(k), mixamo_parents()[k], P.row(k).transpose()});
  const int finger = int(js.size());
  js.push_back({o.prefix + "LeftHandIndex1", LeftHand, P.row(LeftHand).transpose() + Eigen::Vector3d(8, 0, 0)});
  js.push_back({o.prefix + "HeadTop_End", Head, P.row(Head).transpose() + Eigen::Vector3d(0, 18, 0)});
  const int J = int(js.size());
  std::mt19937 rng(5);
  std::vector<Eigen::Matrix3d> B(J, Eigen::Matrix3d::Identity());  // rest world orientations
  if (o.rest_orientations)
    for (int j = 0; j < J; ++j) B[j] = random_quat(rng).toRotationMatrix();

  // World transforms (file axes and units) of every joint at every frame; frame -1 is the rest.
  const int T = o.clip ? o.clip->frame_count() : 0;
  auto world = [&](int t) {
    std::vector<Eigen::Matrix4d> G(J);
    Matrix3dList R;
    Eigen::MatrixX3d X;
    if (t >= 0) forward_kinematics(o.clip->skeleton, o.clip->Q.middleRows(int64_t(t) * 22, 22),
                                   o.clip->root.row(t), R, X);
    for (int j = 0; j < J; ++j) {
      Eigen::Matrix3d Rj = Eigen::Matrix3d::Identity();
      Eigen::Vector3d pj = js[j].rest;
      if (t >= 0) {
        if (j < kMixamoJoints) {
          Rj = R[j];
          pj = X.row(j).transpose();
        } else {  // the extras ride rigidly on their parent
          const int p = js[j].parent;
          Rj = R[p];
          pj = X.row(p).transpose() + R[p] * (js[j].rest - js[p].rest);
        }
      }
      G[j] = rigid(A * Rj * B[j], A * pj * s);
    }
    return G;
  };
  const std::vector<Eigen::Matrix4d> G0 = world(-1);

  aiScene* scene = new aiScene;
  scene->mRootNode = new aiNode("RootNode");
  scene->mMetaData = aiMetadata::Alloc(8);
  scene->mMetaData->Set(7, "TimeMode", int32_t(o.time_mode));
  scene->mMetaData->Set(0, "UnitScaleFactor", double(o.unit_scale_factor));
  scene->mMetaData->Set(1, "UpAxis", int32_t(o.up_axis));
  scene->mMetaData->Set(2, "UpAxisSign", int32_t(o.up_sign));
  scene->mMetaData->Set(3, "FrontAxis", int32_t(o.front_axis));
  scene->mMetaData->Set(4, "FrontAxisSign", int32_t(o.front_sign));
  scene->mMetaData->Set(5, "CoordAxis", int32_t(o.coord_axis));
  scene->mMetaData->Set(6, "CoordAxisSign", int32_t(o.coord_sign));
  std::vector<aiNode*> nodes(J);
  std::vector<std::vector<aiNode*>> kids(J + 1);  // J: the root's children
  for (int j = 0; j < J; ++j) {
    nodes[j] = new aiNode(js[j].name);
    const Eigen::Matrix4d parent = js[j].parent >= 0 ? G0[js[j].parent] : Eigen::Matrix4d::Identity();
    nodes[j]->mTransformation = to_ai(parent.inverse() * G0[j]);
    kids[js[j].parent >= 0 ? js[j].parent : J].push_back(nodes[j]);
  }
  aiNode* body = nullptr;
  if (o.skin || o.mesh_without_bones) {
    body = new aiNode("Body");
    body->mNumMeshes = 1;
    body->mMeshes = new unsigned[1]{0};
    kids[J].push_back(body);
  }
  auto attach = [&](aiNode* n, std::vector<aiNode*>& ch) {
    if (ch.empty()) return;
    n->mNumChildren = unsigned(ch.size());
    n->mChildren = new aiNode*[ch.size()];
    for (size_t i = 0; i < ch.size(); ++i) {
      n->mChildren[i] = ch[i];
      ch[i]->mParent = n;
    }
  };
  for (int j = 0; j < J; ++j) attach(nodes[j], kids[j]);
  attach(scene->mRootNode, kids[J]);

  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial*[1]{new aiMaterial};
  if (body) {
    aiMesh* m = new aiMesh;
    m->mName = "Body";
    m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    m->mNumVertices = unsigned(c.vertex_count());
    m->mVertices = new aiVector3D[m->mNumVertices];
    for (int v = 0; v < c.vertex_count(); ++v) {
      const Eigen::Vector3d x = A * c.V.row(v).transpose() * s;
      m->mVertices[v] = aiVector3D(ai_real(x.x()), ai_real(x.y()), ai_real(x.z()));
    }
    m->mNumFaces = unsigned(c.face_count());
    m->mFaces = new aiFace[m->mNumFaces];
    for (int f = 0; f < c.face_count(); ++f) {
      m->mFaces[f].mNumIndices = 3;
      m->mFaces[f].mIndices = new unsigned[3]{unsigned(c.F(f, 0)), unsigned(c.F(f, 1)), unsigned(c.F(f, 2))};
    }
    if (o.skin) {
      // Per bone (joint node) its weights; the finger takes half of LeftHand's.
      std::vector<std::vector<aiVertexWeight>> w(J);
      for (int v = 0; v < c.vertex_count(); ++v)
        for (int k = 0; k < kMixamoJoints; ++k) {
          const double x = c.W(v, k);
          if (x <= 0) continue;
          if (k == LeftHand) {
            w[k].emplace_back(unsigned(v), ai_real(x / 2));
            w[finger].emplace_back(unsigned(v), ai_real(x / 2));
          } else {
            w[k].emplace_back(unsigned(v), ai_real(x));
          }
        }
      std::vector<int> bones;
      for (int j = 0; j < J; ++j)
        if (!w[j].empty()) bones.push_back(j);
      m->mNumBones = unsigned(bones.size());
      m->mBones = new aiBone*[bones.size()];
      for (size_t b = 0; b < bones.size(); ++b) {
        aiBone* bone = new aiBone;
        const int j = bones[b];
        bone->mName = js[j].name;
        bone->mOffsetMatrix = to_ai(G0[j].inverse());
        bone->mNumWeights = unsigned(w[j].size());
        bone->mWeights = new aiVertexWeight[w[j].size()];
        std::copy(w[j].begin(), w[j].end(), bone->mWeights);
        m->mBones[b] = bone;
      }
    }
    scene->mNumMeshes = 1;
    scene->mMeshes = new aiMesh*[1]{m};
  }
  if (o.clip) {
    aiAnimation* anim = new aiAnimation;
    anim->mName = "Take 001";
    anim->mTicksPerSecond = o.fps;
    anim->mDuration = (T - 1) / o.fps;
    anim->mNumChannels = unsigned(J);
    anim->mChannels = new aiNodeAnim*[J];
    std::vector<std::vector<Eigen::Matrix4d>> frames;
    for (int t = 0; t < T; ++t) frames.push_back(world(t));
    for (int j = 0; j < J; ++j) {
      aiNodeAnim* ch = new aiNodeAnim;
      ch->mNodeName = js[j].name;
      ch->mNumPositionKeys = ch->mNumRotationKeys = ch->mNumScalingKeys = unsigned(T);
      ch->mPositionKeys = new aiVectorKey[T];
      ch->mRotationKeys = new aiQuatKey[T];
      ch->mScalingKeys = new aiVectorKey[T];
      for (int t = 0; t < T; ++t) {
        const Eigen::Matrix4d parent = js[j].parent >= 0 ? frames[t][js[j].parent] : Eigen::Matrix4d::Identity();
        const Eigen::Matrix4d L = parent.inverse() * frames[t][j];
        const Eigen::Quaterniond q(Eigen::Matrix3d(L.topLeftCorner<3, 3>()));
        const double time = t / o.fps;  // assimp's FBX writer takes key times as seconds
        ch->mPositionKeys[t] = aiVectorKey(time, aiVector3D(ai_real(L(0, 3)), ai_real(L(1, 3)), ai_real(L(2, 3))));
        ch->mRotationKeys[t] = aiQuatKey(time, aiQuaternion(ai_real(q.w()), ai_real(q.x()), ai_real(q.y()), ai_real(q.z())));
        ch->mScalingKeys[t] = aiVectorKey(time, aiVector3D(1, 1, 1));
      }
      anim->mChannels[j] = ch;
    }
    scene->mNumAnimations = 1;
    scene->mAnimations = new aiAnimation*[1]{anim};
  }
  return scene;
}

// Writes the scene to tmp_path(name); returns the path, or "" with the exporter's error in `error`.
inline std::string write_synth_fbx(const geo::Character& c, const FbxSynthOptions& o, const std::string& name,
                                   std::string* error = nullptr) {
  aiScene* scene = synth_fbx_scene(c, o);
  Assimp::Exporter ex;
  const std::string path = tmp_path(name);
  const aiReturn r = ex.Export(scene, o.format.c_str(), path);
  delete scene;
  if (r != aiReturn_SUCCESS) {
    if (error) *error = ex.GetErrorString();
    return {};
  }
  return path;
}

}  // namespace geo_test
