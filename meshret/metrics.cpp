#include "meshret/metrics.h"

#include "geometry/forward_kinematics.h"
#include "geometry/skinning.h"
#include "geometry/winding_number.h"

namespace meshret {

namespace {
void check_same(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b, int joints, const char* what) {
  AG_CHECK(a.rows() == b.rows() && a.rows() % joints == 0 && a.rows() > 0, what, ": ", a.rows(), " and ", b.rows(),
           " joint positions (expected the same number of frames of ", joints, " joints)");
}
void check_group_sizes(const ag::Tensor<double>& da, const ag::Tensor<double>& db, const GroupPairs& gp, int g,
                       const char* what) {
  AG_CHECK(da.numel() == int64_t(gp.valid.size()) * 3 && db.numel() == da.numel(), what, ": group ",
           interaction_groups()[g].name, " has ", gp.valid.size(), " pairs but pair vectors of ", da.numel(), " and ",
           db.numel(), " values");
}
}  // namespace

double mse_global(const Eigen::MatrixX3d& P_pred, const Eigen::MatrixX3d& P_true, double height, int joints) {
  check_same(P_pred, P_true, joints, "mse_global");
  return (P_pred - P_true).squaredNorm() / double(P_pred.size()) / (height * height);
}

double mse_local(const Eigen::MatrixX3d& P_pred, const Eigen::MatrixX3d& P_true, double height, int joints) {
  check_same(P_pred, P_true, joints, "mse_local");
  double total = 0;
  for (int64_t t = 0; t < P_pred.rows() / joints; ++t) {
    const Eigen::RowVector3d rp = P_pred.row(t * joints), rt = P_true.row(t * joints);
    for (int j = 0; j < joints; ++j)
      total += ((P_pred.row(t * joints + j) - rp) - (P_true.row(t * joints + j) - rt)).squaredNorm();
  }
  return total / double(P_pred.size()) / (height * height);
}

ContactError contact_error(const std::array<ag::Tensor<double>, kGroups>& d_source,
                           const std::array<ag::Tensor<double>, kGroups>& d_target, const DmiPairs& pairs,
                           double arm_radius_source, double norm_source, double norm_target) {
  ContactError out;
  double total = 0;
  for (int g = 0; g < kGroups; ++g) {
    const geo::BodyPart side = interaction_groups()[g].side;
    if (side != geo::BodyPart::LeftArm && side != geo::BodyPart::RightArm) continue;
    const GroupPairs& gp = pairs.groups[g];
    check_group_sizes(d_source[g], d_target[g], gp, g, "contact_error");
    const double* da = d_source[g].data();
    const double* db = d_target[g].data();
    for (size_t q = 0; q < gp.valid.size(); ++q) {
      if (!gp.valid[q]) continue;
      const double la = Eigen::Map<const Eigen::Vector3d>(da + 3 * q).norm();
      if (la >= 2 * arm_radius_source) continue;
      const double lb = Eigen::Map<const Eigen::Vector3d>(db + 3 * q).norm();
      const double excess = std::max(0.0, lb / norm_target - la / norm_source);
      total += excess * excess;
      ++out.pairs;
    }
  }
  out.value = out.pairs ? total / double(out.pairs) : 0;
  return out;
}

PaperContactError paper_contact_error(const std::array<ag::Tensor<double>, kGroups>& d_source,
                                      const std::array<ag::Tensor<double>, kGroups>& d_target, const DmiPairs& pairs,
                                      const SensorSet& sa, const SensorSet& sb, double height_a, double height_b) {
  PaperContactError out;
  for (size_t k = 0; k < kForearmGroups.size(); ++k) {
    const int g = kForearmGroups[k];
    const GroupPairs& gp = pairs.groups[g];
    check_group_sizes(d_source[g], d_target[g], gp, g, "paper_contact_error");
    const int side = int(interaction_groups()[g].side);
    const double diameter_a = sa.limb_diameter[side], diameter_b = sb.limb_diameter[side];
    AG_CHECK(diameter_a > 0 && diameter_b > 0, "paper_contact_error: no limb diameter for the ",
             geo::body_part_name(geo::BodyPart(side)), " (", diameter_a, " on the source, ", diameter_b,
             " on the target)");
    const double* da = d_source[g].data();
    const double* db = d_target[g].data();
    double total = 0;
    int64_t close = 0;
    for (size_t q = 0; q < gp.valid.size(); ++q) {
      if (!gp.valid[q]) continue;
      const double la = Eigen::Map<const Eigen::Vector3d>(da + 3 * q).norm();
      if (la >= 0.1 * diameter_a) continue;
      const double lb = Eigen::Map<const Eigen::Vector3d>(db + 3 * q).norm();
      const double excess = std::max(0.0, lb - la * height_b / height_a) / diameter_b;
      total += excess * excess;
      ++close;
    }
    out.per_group[k] = close ? total / double(close) : 0;
    out.pairs += close;
  }
  out.value = 0.5 * (out.per_group[0] + out.per_group[1]);
  return out;
}

namespace {

// The arm vertices of both arms, the ones the penetration test counts.
std::vector<int> arm_vertices_of(const geo::Character& c) {
  std::vector<int> arms = c.vertices_of_part(geo::BodyPart::LeftArm);
  const std::vector<int> right = c.vertices_of_part(geo::BodyPart::RightArm);
  arms.insert(arms.end(), right.begin(), right.end());
  return arms;
}

// Calls visit(t, posed arm vertices, torso tree) for each frame t of `frames`, in parallel over
// frames (visit must only write what belongs to its frame). The tree is built on frame 0 and
// refitted to t (refitting keeps the tree's structure and recomputes its sums from the vertices
// alone), as the metric has always done, so a single frame gets the very tree the whole clip's
// pass has there, on any number of threads. Only the torso and arm vertices are skinned.
template <typename Visit>
void visit_penetration_frames(const geo::Character& c, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root,
                              const std::vector<int>& frames, const std::vector<int>& arm_vertices, Visit visit) {
  const int T = int(root.rows());
  AG_CHECK(T > 0 && Q.rows() == int64_t(T) * kJoints, "penetration_percent: ", Q.rows(), " rotations for ", T,
           " frames of 22 joints");
  const std::vector<int> torso_faces = c.faces_of_part(geo::BodyPart::Torso);
  if (torso_faces.empty() || arm_vertices.empty()) return;
  // The skinned rows: the arm vertices first, then the torso's other corners; the torso
  // triangles renumbered onto them.
  std::vector<int> rows = arm_vertices, row_of(size_t(c.vertex_count()), -1);
  for (size_t k = 0; k < rows.size(); ++k) row_of[size_t(rows[k])] = int(k);
  Eigen::MatrixX3i F(Eigen::Index(torso_faces.size()), 3);
  for (size_t f = 0; f < torso_faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = c.F(torso_faces[f], k);
      if (row_of[size_t(v)] < 0) {
        row_of[size_t(v)] = int(rows.size());
        rows.push_back(v);
      }
      F(Eigen::Index(f), k) = row_of[size_t(v)];
    }
  Eigen::MatrixX3d V(Eigen::Index(rows.size()), 3);
  Eigen::MatrixXd W(Eigen::Index(rows.size()), c.W.cols());
  for (size_t k = 0; k < rows.size(); ++k) {
    V.row(Eigen::Index(k)) = c.V.row(rows[k]);
    W.row(Eigen::Index(k)) = c.W.row(rows[k]);
  }
  const Eigen::SparseMatrix<double, Eigen::RowMajor> M = geo::lbs_matrix_sparse(V, W);
  geo::Matrix3dList R;
  Eigen::MatrixX3d P;
  geo::forward_kinematics(c.skeleton, Q, root, R, P);
  const Eigen::Index A = Eigen::Index(arm_vertices.size());
  const geo::WindingNumberTree tree_at_frame0(M * geo::lbs_transforms(c.rest_joints, R, P, 0), F);
#pragma omp parallel
  {
    geo::WindingNumberTree tree = tree_at_frame0;
    Eigen::MatrixX3d posed;
#pragma omp for schedule(dynamic)
    for (size_t k = 0; k < frames.size(); ++k) {
      const int t = frames[k];
      posed = M * geo::lbs_transforms(c.rest_joints, R, P, t);
      tree.refit(posed);
      visit(t, Eigen::MatrixX3d(posed.topRows(A)), tree);
    }
  }
}
}  // namespace

std::vector<double> penetration_per_frame(const geo::Character& c, const Eigen::MatrixX4d& Q,
                                          const Eigen::MatrixX3d& root) {
  std::vector<double> percent(size_t(root.rows()), 0.0);
  std::vector<int> frames(percent.size());
  for (size_t t = 0; t < frames.size(); ++t) frames[t] = int(t);
  visit_penetration_frames(c, Q, root, frames, arm_vertices_of(c),
                           [&](int t, const Eigen::MatrixX3d& arms, const geo::WindingNumberTree& tree) {
                             percent[size_t(t)] = 100.0 * tree.inside_fraction(arms);
                           });
  return percent;
}

double penetration_percent(const geo::Character& c, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root) {
  const std::vector<double> percent = penetration_per_frame(c, Q, root);
  double total = 0;
  for (double p : percent) total += p;
  return total / double(percent.size());
}

std::vector<int> penetrating_arm_vertices(const geo::Character& c, const Eigen::MatrixX4d& Q,
                                          const Eigen::MatrixX3d& root, int frame) {
  AG_CHECK(frame >= 0 && frame < root.rows(), "penetrating_arm_vertices: frame ", frame, " of ", root.rows());
  const std::vector<int> arm_vertices = arm_vertices_of(c);
  std::vector<int> inside;
  visit_penetration_frames(c, Q, root, {frame}, arm_vertices,
                           [&](int, const Eigen::MatrixX3d& arms, const geo::WindingNumberTree& tree) {
                             for (int k = 0; k < int(arms.rows()); ++k)
                               if (tree.query(Eigen::Vector3d(arms.row(k).transpose())) > 0.5)
                                 inside.push_back(arm_vertices[size_t(k)]);
                           });
  return inside;
}

geo::MixamoClip copy_retarget(const geo::MixamoClip& source, const geo::Character& source_character,
                              const geo::Character& target_character) {
  geo::MixamoClip out = source;
  out.skeleton = target_character.skeleton;
  AG_CHECK(source_character.hip_height > 0, "copy_retarget: the source character ", source_character.name,
           " has no hip height");
  out.root = source.root * (target_character.hip_height / source_character.hip_height);
  return out;
}

}  // namespace meshret
