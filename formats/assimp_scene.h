// A file read through assimp (Debian's libassimp-dev): its node tree with rest transforms and
// the units and axes its metadata states. Shared by the FBX character and motion loaders; only
// geometry/*.cpp include it, so assimp stays a private dependency of the geometry library.
//
// Import settings, and why:
//   - AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS off: with it on (assimp's default) every FBX node with
//     a pre-rotation, pivot or offset (Mixamo's joints have PreRotation) is split into a chain of
//     "NAME_$AssimpFbx$_PreRotation" / "_Translation" / ... helper nodes, so the joint named NAME
//     carries only part of its transform and animation channels land on the helpers. Off, each
//     FBX model is one node whose transform (and animation) has the pivots baked in.
//   - aiProcess_Triangulate (polygons -> triangles) and aiProcess_ValidateDataStructure (indices
//     in range, bones' vertex ids valid), so corrupt files fail here with assimp's message.
//   - Units and axes are not converted by assimp: FBX geometry comes in file units (the
//     GlobalSettings UnitScaleFactor, cm per unit, is only reported in the metadata), and
//     UpAxis/CoordAxis likewise. file_to_project() applies them.
//
// Legend: N nodes.
#pragma once

#include <Eigen/Core>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <assimp/scene.h>

namespace Assimp {
class Importer;
}

namespace geo {

struct AssimpNode {
  std::string name;
  int parent = -1;        // index into AssimpFile::nodes, parents first
  const aiNode* node = nullptr;
  Eigen::Matrix4d local;  // the node's static (rest) transform
  Eigen::Matrix4d global;
};

struct AssimpFile {
  std::string path;
  std::shared_ptr<Assimp::Importer> importer;  // owns scene
  const aiScene* scene = nullptr;
  std::vector<AssimpNode> nodes;  // N, depth first from the root
  std::map<const aiNode*, int> index;
  double unit_cm = 0;  // cm per file unit from UnitScaleFactor; 0 when the file states none
  // Rotation from file axes to Y up, +X coord (the character's left in the Mixamo convention);
  // identity when the file states none.
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  bool axes_stated = false;
  std::string axes_text;  // e.g. "UpAxis +Z, CoordAxis +X" for messages

  int find(const std::string& name) const;  // -1 when absent
};

// Reads `path`, or, when `bytes` is given, those bytes as the file `path` names (its extension
// tells assimp the format; the fuzz target reads from memory); returns an error naming the file
// (empty on success).
std::string read_assimp_file(const std::string& path, AssimpFile& out, const std::string* bytes = nullptr);

Eigen::Matrix4d to_eigen(const aiMatrix4x4& m);

// The rotation part of a transform with its scale divided out (columns normalised; assimp's
// nodes may carry a uniform scale, e.g. an Armature node scaled by 0.01).
Eigen::Matrix3d rotation_part(const Eigen::Matrix4d& M);

// World bind transform of every node (N): G_mesh * inverse(offset) for a node that is a bone of
// a mesh (assimp's offset matrix maps mesh space to bone space at bind time; the first mesh
// naming the bone wins); for any other node, its nearest bone ancestor's carried through the node
// transforms (B_a * N_a^-1 * N_j); without a bone ancestor, its own global transform. An
// error names the file and the bone.
std::string bind_pose(const AssimpFile& f, std::vector<Eigen::Matrix4d>& bind, std::vector<char>* is_bone = nullptr);

// "assumed ..." text for a file's units and axes, for the loaders' messages.
std::string describe_units_and_axes(const AssimpFile& f, double unit_cm_used, bool axes_used);

}  // namespace geo
