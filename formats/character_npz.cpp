#include "formats/character_npz.h"

#include "formats/npz.h"

#include <cmath>
#include <filesystem>

namespace geo {

namespace {
// Checks that array `key` exists, is numeric, has rank 2 with `cols` columns (and `rows` rows
// when rows >= 0) and finite values.
std::string get_matrix(const NpzReadResult& z, const std::string& path, const std::string& key, long rows, long cols,
                       Eigen::MatrixXd& M) {
  auto it = z.arrays.find(key);
  if (it == z.arrays.end()) return path + ": array '" + key + "' is missing";
  const NpyArray& a = it->second;
  if (a.is_string()) return path + ": array '" + key + "' holds strings, expected numbers";
  auto shape_text = [&] {
    std::string s = "(";
    for (size_t i = 0; i < a.shape.size(); ++i) s += (i ? ", " : "") + std::to_string(a.shape[i]);
    return s + ")";
  };
  if (a.shape.size() != 2 || a.shape[1] != cols || (rows >= 0 && a.shape[0] != rows))
    return path + ": array '" + key + "' has shape " + shape_text() + ", expected (" +
           (rows >= 0 ? std::to_string(rows) : std::string("N")) + ", " + std::to_string(cols) + ")";
  M = a.matrix();
  for (Eigen::Index r = 0; r < M.rows(); ++r)
    for (Eigen::Index c = 0; c < M.cols(); ++c)
      if (!std::isfinite(M(r, c)))
        return path + ": array '" + key + "' row " + std::to_string(r) + " column " + std::to_string(c) +
               " is not finite";
  return {};
}

// The character in an npz that has been read (z), named `path` in messages.
CharacterLoadResult character_from_npz(const NpzReadResult& z, const std::string& path, const NpzCharacterOptions& options) {
  CharacterLoadResult res;
  if (!z.ok()) {
    res.error = z.error;
    return res;
  }
  Character& c = res.character;
  c.source = path;
  c.name = std::filesystem::path(path).stem().string();
  c.warnings = z.warnings;

  Eigen::MatrixXd V, F, W, S;
  if (std::string e = get_matrix(z, path, "rest_vertices", -1, 3, V); !e.empty()) return res.error = e, res;
  if (std::string e = get_matrix(z, path, "rest_faces", -1, 3, F); !e.empty()) return res.error = e, res;
  if (std::string e = get_matrix(z, path, "skinning_weights", V.rows(), kMixamoJoints, W); !e.empty())
    return res.error = e, res;
  if (std::string e = get_matrix(z, path, "skeleton", kMixamoJoints, 3, S); !e.empty()) return res.error = e, res;
  auto jn = z.arrays.find("joint_names");
  if (jn == z.arrays.end()) return res.error = path + ": array 'joint_names' is missing", res;
  if (!jn->second.is_string() || jn->second.strings.size() != kMixamoJoints)
    return res.error = path + ": array 'joint_names' must hold 22 strings", res;
  if (V.rows() == 0) return res.error = path + ": array 'rest_vertices' is empty", res;
  if (F.rows() == 0) return res.error = path + ": array 'rest_faces' is empty", res;

  // Map the file's joint order onto the 22-joint order by name.
  const auto& names = mixamo_joint_names();
  std::vector<int> col(kMixamoJoints, -1);  // 22 index -> file column
  for (int i = 0; i < kMixamoJoints; ++i) {
    const std::string n = strip_joint_prefix(jn->second.strings[i]);
    int k = -1;
    for (int q = 0; q < kMixamoJoints; ++q)
      if (names[q] == n) k = q;
    if (k < 0)
      return res.error = path + ": array 'joint_names' entry " + std::to_string(i) + " is '" + jn->second.strings[i] +
                         "', not one of the 22 Mixamo joints",
             res;
    if (col[k] >= 0) return res.error = path + ": array 'joint_names' lists '" + n + "' twice", res;
    col[k] = i;
  }
  bool reordered = false;
  Eigen::MatrixX3d offsets(kMixamoJoints, 3);
  c.W.resize(V.rows(), kMixamoJoints);
  for (int k = 0; k < kMixamoJoints; ++k) {
    reordered |= col[k] != k;
    offsets.row(k) = S.row(col[k]);
    c.W.col(k) = W.col(col[k]);
  }
  if (reordered) c.warnings.push_back(path + ": joint_names are not in the standard order; reordered by name");
  c.skeleton = make_mixamo_skeleton(offsets);

  c.V = V;
  if (options.vertices_relative_to_hips) c.V.rowwise() += offsets.row(0);
  c.F.resize(F.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const double x = F(f, k);
      if (x != std::floor(x) || x < 0 || x >= static_cast<double>(V.rows()))
        return res.error = path + ": array 'rest_faces' row " + std::to_string(f) + " refers to vertex " +
                           std::to_string(x) + ", out of range 0.." + std::to_string(V.rows() - 1),
               res;
      c.F(f, k) = static_cast<int>(x);
    }
  if (std::string e = finalize_character(c, options.check); !e.empty()) return res.error = e, res;
  res.warnings = c.warnings;
  return res;
}

}  // namespace

CharacterLoadResult load_character_npz(const std::string& path, const NpzCharacterOptions& options) {
  return character_from_npz(read_npz(path), path, options);
}

CharacterLoadResult load_character_npz_bytes(const std::string& bytes, const std::string& path,
                                             const NpzCharacterOptions& options) {
  return character_from_npz(read_npz_bytes(bytes, path), path, options);
}

}  // namespace geo
