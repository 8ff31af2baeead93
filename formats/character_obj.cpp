#include "formats/character_obj.h"

#include "formats/bvh_file.h"
#include "files/input_file.h"
#include "formats/mixamo_reduction.h"
#include "formats/weights_file.h"

#include <tiny_obj_loader.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace geo {

namespace {
// Line number of the n-th (0-based) face line ("f ...") of an OBJ file, for messages.
int face_line(const std::string& path, long n) {
  std::ifstream in(path);
  std::string line;
  int ln = 0;
  long k = -1;
  while (std::getline(in, line)) {
    ++ln;
    size_t p = line.find_first_not_of(" \t");
    if (p != std::string::npos && line[p] == 'f' && p + 1 < line.size() && (line[p + 1] == ' ' || line[p + 1] == '\t'))
      if (++k == n) return ln;
  }
  return 0;
}
}  // namespace

CharacterLoadResult load_character_obj(const std::string& path, const ObjCharacterOptions& options) {
  CharacterLoadResult res;
  Character& c = res.character;
  c.source = path;
  c.name = std::filesystem::path(path).stem().string();
  if (!std::filesystem::is_regular_file(path)) return res.error = files::cannot_open_message(path), res;

  tinyobj::ObjReaderConfig cfg;
  cfg.triangulate = false;  // fan-triangulate ourselves so that face numbers map to file lines
  cfg.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, cfg)) {
    std::string e = reader.Error();
    while (!e.empty() && e.back() == '\n') e.pop_back();
    return res.error = path + ": " + (e.empty() ? std::string("OBJ parse failed") : e), res;
  }
  if (!reader.Warning().empty()) {
    std::string w = reader.Warning();
    while (!w.empty() && w.back() == '\n') w.pop_back();
    c.warnings.push_back(path + ": " + w);
  }
  const auto& attrib = reader.GetAttrib();
  const long nV = static_cast<long>(attrib.vertices.size() / 3);
  if (nV == 0) return res.error = path + ": no vertices ('v' lines)", res;
  c.V.resize(nV, 3);
  for (long v = 0; v < nV; ++v)
    for (int a = 0; a < 3; ++a) {
      const double x = attrib.vertices[3 * v + a];
      if (!std::isfinite(x)) return res.error = path + ": vertex " + std::to_string(v + 1) + " has a non-finite coordinate", res;
      c.V(v, a) = x;
    }
  std::vector<Eigen::Vector3i> tris;
  long face = 0;
  for (const auto& shape : reader.GetShapes()) {
    size_t idx = 0;
    for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f, ++face) {
      const int n = shape.mesh.num_face_vertices[f];
      std::vector<int> vi(n);
      for (int k = 0; k < n; ++k) {
        const int v = shape.mesh.indices[idx + k].vertex_index;
        if (v < 0 || v >= nV)
          return res.error = path + ":" + std::to_string(face_line(path, face)) + ": face " + std::to_string(face + 1) +
                             " (shape '" + shape.name + "') refers to vertex " + std::to_string(v + 1) +
                             ", out of range 1.." + std::to_string(nV),
                 res;
        vi[k] = v;
      }
      if (n < 3)
        return res.error = path + ":" + std::to_string(face_line(path, face)) + ": face " + std::to_string(face + 1) +
                           " has " + std::to_string(n) + " vertices",
               res;
      for (int k = 1; k + 1 < n; ++k) tris.emplace_back(vi[0], vi[k], vi[k + 1]);
      idx += n;
    }
  }
  if (tris.empty()) return res.error = path + ": no faces ('f' lines)", res;
  c.F.resize(tris.size(), 3);
  for (size_t i = 0; i < tris.size(); ++i) c.F.row(i) = tris[i].transpose();

  // Weights file (may carry the skeleton).
  WeightsReadResult wr;
  if (!options.weights_path.empty()) {
    wr = read_weights_file(options.weights_path, nV);
    if (!wr.ok()) return res.error = wr.error, res;
    if (wr.file.W.rows() != nV)
      return res.error = options.weights_path + ": gives weights for " + std::to_string(wr.file.W.rows()) +
                         " vertices, " + path + " has " + std::to_string(nV),
             res;
  }
  // Skeleton.
  if (options.skeleton) {
    c.skeleton = *options.skeleton;
  } else if (wr.file.has_skeleton) {
    c.skeleton = wr.file.skeleton;
  } else if (!options.skeleton_bvh.empty()) {
    const BvhReadResult b = read_bvh(options.skeleton_bvh);
    if (!b.ok()) return res.error = b.error, res;
    const MixamoReductionResult m = reduce_to_mixamo(b.bvh, options.skeleton_bvh);
    if (!m.ok()) return res.error = m.error, res;
    c.skeleton = m.clip.skeleton;
  } else {
    return res.error = path + ": an OBJ has no skeleton: give a weights file with joint lines, a skeleton BVH or a skeleton",
           res;
  }
  if (c.skeleton.joint_count() != kMixamoJoints)
    return res.error = path + ": the skeleton has " + std::to_string(c.skeleton.joint_count()) + " joints, expected 22", res;

  to_rest_convention(c, options.convention, c.warnings);
  if (!options.weights_path.empty()) {
    c.W = wr.file.W;
  } else {
    c.W = bone_distance_weights(c.V, rest_joint_positions(c.skeleton), options.bone_weights);
    c.warnings.push_back(path + ": no skinning weights given; derived from distances to the bones (approximate)");
  }
  if (options.convention.t_pose) to_t_pose(c, c.warnings);
  if (std::string e = finalize_character(c, options.check); !e.empty()) return res.error = e, res;
  res.warnings = c.warnings;
  return res;
}

}  // namespace geo
