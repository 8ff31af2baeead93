#include "formats/assimp_scene.h"

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "files/child_process.h"
#include "files/input_file.h"
#include "geometry/rotation.h"

#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>

namespace geo {

Eigen::Matrix4d to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = m[r][c];
  return M;
}

Eigen::Matrix3d rotation_part(const Eigen::Matrix4d& M) {
  Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  for (int c = 0; c < 3; ++c) {
    const double n = R.col(c).norm();
    if (n > 0) R.col(c) /= n;
  }
  return R;
}

int AssimpFile::find(const std::string& name) const {
  for (size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].name == name) return int(i);
  return -1;
}

namespace {

bool metadata_number(const aiScene* s, const char* key, double& out) {
  if (!s->mMetaData) return false;
  double d;
  float f;
  int32_t i;
  if (s->mMetaData->Get(key, d)) return out = d, true;
  if (s->mMetaData->Get(key, f)) return out = f, true;
  if (s->mMetaData->Get(key, i)) return out = i, true;
  return false;
}

std::string signed_axis(int axis, int sign) {
  return std::string(sign < 0 ? "-" : "+") + char('X' + axis);
}

std::shared_ptr<Assimp::Importer> configured_importer() {
  auto importer = std::make_shared<Assimp::Importer>();
  importer->SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, false);
  importer->SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_CAMERAS, false);
  importer->SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_LIGHTS, false);
  importer->SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_TEXTURES, false);
  return importer;
}

constexpr unsigned kImportFlags = aiProcess_Triangulate | aiProcess_ValidateDataStructure;

}  // namespace

std::string read_assimp_file(const std::string& path, AssimpFile& f, const std::string* bytes) {
  f.path = path;
  std::error_code ec;
  if (!bytes && !std::filesystem::is_regular_file(path, ec)) return files::cannot_open_message(path);
  // A file from disk may come from anywhere, and assimp (Debian's build, not fuzzed with our
  // instrumentation) can crash on a malformed one. It is parsed once in a child process first,
  // so that a crash there is this file's error rather than the end of a batch. This parses the
  // file twice; assimp is deterministic, so the second parse, here, ends as the first did. In
  // memory (the fuzzers) the bytes are parsed here only, so that a crash is the fuzzer's to see.
  if (!bytes) {
    const std::string crash = files::crash_in_child([&] { configured_importer()->ReadFile(path, kImportFlags); });
    if (!crash.empty())
      return path + ": assimp crashed while reading it (the parse, run in a child process, was " + crash +
             "); the file is corrupt, or assimp has a bug: re-export it";
  }
  f.importer = configured_importer();
  const unsigned flags = kImportFlags;
  if (bytes) {
    std::string hint = std::filesystem::path(path).extension().string();
    if (!hint.empty()) hint.erase(0, 1);  // "fbx"
    f.scene = f.importer->ReadFileFromMemory(bytes->data(), bytes->size(), flags, hint.c_str());
  } else {
    f.scene = f.importer->ReadFile(path, flags);
  }
  if (!f.scene) {
    std::string e = f.importer->GetErrorString();
    while (!e.empty() && (e.back() == '\n' || e.back() == ' ')) e.pop_back();
    return path + ": assimp cannot read it (" + (e.empty() ? std::string("unknown error") : e) +
           "; a truncated or corrupt file?)";
  }
  if (!f.scene->mRootNode) return path + ": the file holds no node hierarchy";
  // Depth first with an explicit stack; parents come before their children.
  std::vector<std::pair<const aiNode*, int>> stack{{f.scene->mRootNode, -1}};
  while (!stack.empty()) {
    auto [n, parent] = stack.back();
    stack.pop_back();
    if (f.nodes.size() > 1000000) return path + ": implausibly many nodes (a cycle in the hierarchy?)";
    AssimpNode a;
    a.name = n->mName.C_Str();
    a.parent = parent;
    a.node = n;
    a.local = to_eigen(n->mTransformation);
    if (!a.local.allFinite()) return path + ": node '" + a.name + "' has a transform that is not finite";
    a.global = parent >= 0 ? Eigen::Matrix4d(f.nodes[size_t(parent)].global * a.local) : a.local;
    const int me = int(f.nodes.size());
    f.index[n] = me;
    f.nodes.push_back(a);
    for (unsigned c = n->mNumChildren; c-- > 0;)
      if (n->mChildren[c]) stack.emplace_back(n->mChildren[c], me);
  }

  double unit = 0;
  if (metadata_number(f.scene, "UnitScaleFactor", unit)) {
    if (!(unit > 0) || !std::isfinite(unit))
      return path + ": GlobalSettings UnitScaleFactor is " + std::to_string(unit) + ", not a positive number";
    f.unit_cm = unit;
  }
  double up = 0, up_sign = 0, coord = 0, coord_sign = 0;
  if (metadata_number(f.scene, "UpAxis", up) && metadata_number(f.scene, "UpAxisSign", up_sign) &&
      metadata_number(f.scene, "CoordAxis", coord) && metadata_number(f.scene, "CoordAxisSign", coord_sign)) {
    const int u = int(up), c = int(coord), us = up_sign < 0 ? -1 : 1, cs = coord_sign < 0 ? -1 : 1;
    if (u < 0 || u > 2 || c < 0 || c > 2 || u == c)
      return path + ": GlobalSettings UpAxis " + std::to_string(u) + " and CoordAxis " + std::to_string(c) +
             " do not name two different axes 0..2";
    // Rows: the project's X (coord), Y (up) and Z (= X x Y, right-handed) in file coordinates.
    // The front axis is derived rather than read: FBX's FrontAxisSign follows the axis
    // system's parity, not the way the character faces, and the rest-pose convention finds the
    // facing from the skeleton anyway.
    Eigen::Vector3d x = Eigen::Vector3d::Zero(), y = Eigen::Vector3d::Zero();
    x[c] = cs;
    y[u] = us;
    f.axes.row(0) = x.transpose();
    f.axes.row(1) = y.transpose();
    f.axes.row(2) = x.cross(y).transpose();
    f.axes_stated = true;
    f.axes_text = "UpAxis " + signed_axis(u, us) + ", CoordAxis " + signed_axis(c, cs);
  }
  return {};
}

std::string bind_pose(const AssimpFile& f, std::vector<Eigen::Matrix4d>& bind, std::vector<char>* is_bone) {
  const size_t N = f.nodes.size();
  std::vector<char> bone(N, 0);
  bind.assign(N, Eigen::Matrix4d::Identity());
  for (size_t n = 0; n < N; ++n)
    for (unsigned i = 0; i < f.nodes[n].node->mNumMeshes; ++i) {
      const unsigned mi = f.nodes[n].node->mMeshes[i];
      if (mi >= f.scene->mNumMeshes) return f.path + ": node '" + f.nodes[n].name + "' refers to a missing mesh";
      const aiMesh* m = f.scene->mMeshes[mi];
      for (unsigned b = 0; b < m->mNumBones; ++b) {
        const aiBone* ab = m->mBones[b];
        const int bn = f.find(ab->mName.C_Str());
        if (bn < 0)
          return f.path + ": mesh '" + m->mName.C_Str() + "': bone '" + ab->mName.C_Str() + "' has no node in the hierarchy";
        const std::optional<Eigen::Matrix4d> offset_inverse = safe_inverse(to_eigen(ab->mOffsetMatrix));
        if (!offset_inverse)
          return f.path + ": bone '" + ab->mName.C_Str() + "' has a singular or non-finite offset matrix";
        if (!bone[size_t(bn)]) bind[size_t(bn)] = f.nodes[n].global * *offset_inverse;
        bone[size_t(bn)] = 1;
      }
    }
  // Parents come first, so a node's ancestors are settled before it.
  std::vector<int> carrier(N, -1);  // nearest bone ancestor (or self)
  for (size_t n = 0; n < N; ++n) {
    if (bone[n]) {
      carrier[n] = int(n);
      continue;
    }
    const int p = f.nodes[n].parent;
    carrier[n] = p >= 0 ? carrier[size_t(p)] : -1;
    const int a = carrier[n];
    bind[n] = a >= 0 ? Eigen::Matrix4d(bind[size_t(a)] * f.nodes[size_t(a)].global.inverse() * f.nodes[n].global)
                     : f.nodes[n].global;
  }
  if (is_bone) *is_bone = bone;
  return {};
}

std::string describe_units_and_axes(const AssimpFile& f, double unit_cm_used, bool axes_used) {
  std::ostringstream s;
  s << f.path << ": assumed ";
  if (f.unit_cm > 0 && unit_cm_used == f.unit_cm)
    s << unit_cm_used << " cm per unit (the file's UnitScaleFactor)";
  else if (unit_cm_used > 0)
    s << unit_cm_used << " cm per unit (given" << (f.unit_cm > 0 ? ", overriding the file's " + std::to_string(f.unit_cm) : std::string()) << ")";
  else
    s << "units from the height (the file states no UnitScaleFactor)";
  s << "; axes: ";
  if (axes_used && f.axes_stated)
    s << "the file's " << f.axes_text << " taken as up and the character's left";
  else if (f.axes_stated)
    s << "the file's " << f.axes_text << " ignored (given axes)";
  else
    s << "none stated, found from the skeleton";
  return s.str();
}

}  // namespace geo
