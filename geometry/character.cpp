#include "geometry/character.h"

#include "geometry/forward_kinematics.h"
#include "geometry/rotation.h"
#include "geometry/skinning.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace geo {

const char* body_part_name(BodyPart p) {
  static const char* n[] = {"torso", "head", "left arm", "right arm", "left leg", "right leg"};
  return n[static_cast<int>(p)];
}

int segment_of_joint(int j) {
  switch (j) {
    case LeftToeBase: return LeftFoot;
    case RightToeBase: return RightFoot;
    case LeftShoulder:
    case RightShoulder: return Spine2;
    default: return j;
  }
}

BodyPart body_part_of_joint(int j) {
  switch (segment_of_joint(j)) {
    case Hips: case Spine: case Spine1: case Spine2: return BodyPart::Torso;
    case Neck: case Head: return BodyPart::Head;
    case LeftArm: case LeftForeArm: case LeftHand: return BodyPart::LeftArm;
    case RightArm: case RightForeArm: case RightHand: return BodyPart::RightArm;
    case LeftUpLeg: case LeftLeg: case LeftFoot: return BodyPart::LeftLeg;
    default: return BodyPart::RightLeg;
  }
}

std::vector<int> Character::faces_of_part(BodyPart p) const {
  std::vector<int> out;
  for (Eigen::Index f = 0; f < face_part.size(); ++f)
    if (face_part[f] == static_cast<int>(p)) out.push_back(static_cast<int>(f));
  return out;
}

std::vector<int> Character::vertices_of_part(BodyPart p) const {
  std::vector<int> out;
  for (Eigen::Index v = 0; v < vertex_part.size(); ++v)
    if (vertex_part[v] == static_cast<int>(p)) out.push_back(static_cast<int>(v));
  return out;
}

std::string finalize_character(Character& c, const CharacterCheckOptions& opt) {
  const std::string& src = c.source.empty() ? c.name : c.source;
  auto warn = [&](const std::string& w) { c.warnings.push_back(src + ": " + w); };
  const auto& names = mixamo_joint_names();
  const Eigen::Index nV = c.V.rows(), nF = c.F.rows();
  if (nV == 0) return src + ": the mesh has no vertices";
  if (nF == 0) return src + ": the mesh has no triangles";
  if (c.W.rows() != nV || c.W.cols() != kMixamoJoints)
    return src + ": skinning weights are " + std::to_string(c.W.rows()) + " x " + std::to_string(c.W.cols()) +
           ", expected " + std::to_string(nV) + " x 22";
  if (c.skeleton.joint_count() != kMixamoJoints) return src + ": the skeleton must have the 22 Mixamo joints";
  for (int j = 0; j < kMixamoJoints; ++j)
    if (c.skeleton.names[j] != names[j] || c.skeleton.parents[j] != mixamo_parents()[j])
      return src + ": skeleton joint " + std::to_string(j) + " is '" + c.skeleton.names[j] + "', expected '" +
             names[j] + "' with the Mixamo parent";
  if (std::string e = check_skeleton(c.skeleton); !e.empty()) return src + ": " + e;
  for (Eigen::Index v = 0; v < nV; ++v)
    if (!c.V.row(v).allFinite()) return src + ": vertex " + std::to_string(v) + " has a non-finite coordinate";
  for (Eigen::Index f = 0; f < nF; ++f)
    for (int k = 0; k < 3; ++k)
      if (c.F(f, k) < 0 || c.F(f, k) >= nV)
        return src + ": triangle " + std::to_string(f) + " refers to vertex " + std::to_string(c.F(f, k)) +
               ", out of range 0.." + std::to_string(nV - 1);
  int degenerate = 0;
  for (Eigen::Index f = 0; f < nF; ++f)
    if (c.F(f, 0) == c.F(f, 1) || c.F(f, 1) == c.F(f, 2) || c.F(f, 0) == c.F(f, 2)) ++degenerate;
  if (degenerate) warn(std::to_string(degenerate) + " triangle(s) repeat a vertex");

  // Weights: finite, non-negative, rows summing to one.
  int off_rows = 0;
  double worst_sum = 1.0;
  for (Eigen::Index v = 0; v < nV; ++v) {
    for (int j = 0; j < kMixamoJoints; ++j) {
      const double w = c.W(v, j);
      if (!std::isfinite(w))
        return src + ": skinning weight of vertex " + std::to_string(v) + ", joint " + names[j] + " is not finite";
      if (w < -1e-6)
        return src + ": skinning weight of vertex " + std::to_string(v) + ", joint " + names[j] + " is negative (" +
               std::to_string(w) + ")";
      if (w < 0) c.W(v, j) = 0;
    }
    const double s = c.W.row(v).sum();
    if (!(s > 1e-9)) return src + ": vertex " + std::to_string(v) + " has no skinning weight (row sums to 0)";
    if (std::abs(s - 1.0) > opt.weight_sum_tolerance) {
      ++off_rows;
      if (std::abs(s - 1.0) > std::abs(worst_sum - 1.0)) worst_sum = s;
    }
    c.W.row(v) /= s;
  }
  if (off_rows)
    warn(std::to_string(off_rows) + " skinning-weight row(s) did not sum to one (worst " + std::to_string(worst_sum) +
         "); renormalised");

  c.rest_joints = rest_joint_positions(c.skeleton);
  // Derived labels.
  c.vertex_joint.resize(nV);
  c.vertex_segment.resize(nV);
  c.vertex_part.resize(nV);
  c.joint_vertices.assign(kMixamoJoints, {});
  Eigen::MatrixXd Wseg = Eigen::MatrixXd::Zero(nV, kMixamoJoints);
  for (int j = 0; j < kMixamoJoints; ++j) Wseg.col(segment_of_joint(j)) += c.W.col(j);
  for (Eigen::Index v = 0; v < nV; ++v) {
    Eigen::Index a, s;
    c.W.row(v).maxCoeff(&a);
    Wseg.row(v).maxCoeff(&s);
    c.vertex_joint[v] = static_cast<int>(a);
    c.vertex_segment[v] = static_cast<int>(s);
    c.vertex_part[v] = static_cast<int>(body_part_of_joint(static_cast<int>(s)));
    c.joint_vertices[a].push_back(static_cast<int>(v));
  }
  c.face_segment.resize(nF);
  c.face_part.resize(nF);
  for (Eigen::Index f = 0; f < nF; ++f) {
    const Eigen::RowVectorXd s = Wseg.row(c.F(f, 0)) + Wseg.row(c.F(f, 1)) + Wseg.row(c.F(f, 2));
    Eigen::Index a;
    s.maxCoeff(&a);
    c.face_segment[f] = static_cast<int>(a);
    c.face_part[f] = static_cast<int>(body_part_of_joint(static_cast<int>(a)));
  }

  // Heights.
  c.floor_y = c.V.col(1).minCoeff();
  double top = c.V.col(1).maxCoeff();
  if (!c.joint_vertices[Head].empty()) {
    top = -1e300;
    for (int v : c.joint_vertices[Head]) top = std::max(top, c.V(v, 1));
  }
  c.height = top - c.floor_y;
  c.hip_height = c.rest_joints(Hips, 1) - c.floor_y;
  if (!(c.height > 0)) return src + ": the mesh has zero height";

  // The skeleton must sit inside the mesh's bounding box.
  const Eigen::RowVector3d lo = c.V.colwise().minCoeff(), hi = c.V.colwise().maxCoeff();
  const double margin = opt.bbox_margin * (hi - lo).norm();
  for (int j = 0; j < kMixamoJoints; ++j) {
    const Eigen::RowVector3d p = c.rest_joints.row(j);
    if ((p.array() < lo.array() - margin).any() || (p.array() > hi.array() + margin).any())
      return src + ": joint " + names[j] + " at (" + std::to_string(p(0)) + ", " + std::to_string(p(1)) + ", " +
             std::to_string(p(2)) + ") lies outside the mesh bounding box (" + std::to_string(lo(0)) + ".." +
             std::to_string(hi(0)) + ", " + std::to_string(lo(1)) + ".." + std::to_string(hi(1)) + ", " +
             std::to_string(lo(2)) + ".." + std::to_string(hi(2)) + "): skeleton and mesh do not match";
  }

  // Defects.
  c.joints_without_weight.clear();
  c.joints_without_vertices.clear();
  std::string nw, nv;
  for (int j = 0; j < kMixamoJoints; ++j) {
    if (c.W.col(j).maxCoeff() <= 0) {
      c.joints_without_weight.push_back(j);
      nw += (nw.empty() ? "" : ", ") + names[j];
    }
    if (c.joint_vertices[j].empty()) {
      c.joints_without_vertices.push_back(j);
      nv += (nv.empty() ? "" : ", ") + names[j];
    }
  }
  if (!nw.empty()) warn("no skinning weight at all on " + nw + " (those joints move no vertex)");
  // Joints that dominate no vertex are common on real skins (mid-spine, neck, clavicles) and
  // harmless for the segments, so they are recorded without a warning, except in the
  // partial-mesh message below.
  const double head_y = c.rest_joints(Head, 1);
  const double mesh_top = hi(1);
  if (c.joint_vertices[Head].empty() || mesh_top < head_y + 0.02 * (mesh_top - c.floor_y)) {
    c.partial_mesh = true;
    warn("partial mesh: the top of the mesh (y = " + std::to_string(mesh_top) + ") does not rise above the Head joint (y = " +
         std::to_string(head_y) + ")" + (nv.empty() ? std::string() : "; no vertex is dominated by " + nv) +
         "; the file does not hold a closed body surface");
  }
  return {};
}

void to_t_pose(Character& c, std::vector<std::string>& warnings, double tolerance_deg) {
  const RestPoseChange change = t_pose_change(c.skeleton, tolerance_deg);
  if (!change.active() || c.W.rows() != c.V.rows() || c.W.cols() != kMixamoJoints) return;
  Matrix3dList R;
  Eigen::MatrixX3d P;
  forward_kinematics(c.skeleton, change_pose(change), c.skeleton.offsets.row(0), R, P);
  c.rest_change = change;
  c.rest_change.file_vertices = c.V;
  // The file's rest mesh is most likely the character's own T-posed mesh skinned into the file's
  // pose by its tool; inverting that skinning gives the T-posed mesh back (skinning forward with
  // the change would not where the weights blend: docs/YOUR_CHARACTER.md, "A-pose").
  c.V = unskin_inverse(c.V, c.W, rest_joint_positions(c.skeleton), R, P);
  c.skeleton = t_pose_skeleton(change);
  const std::string& src = c.source.empty() ? c.name : c.source;
  warnings.push_back(src + ": the rest pose is not a T-pose (an arm bone " + std::to_string(change.max_angle_deg) +
                     " degrees off horizontal): the arms were posed into the T-pose and the rest mesh unskinned into it; "
                     "output is written back on the file's own rest pose");
  // Skinning may lift the lowest vertex (a hand that hung lowest): the floor stays at y = 0.
  const double floor = c.V.col(1).minCoeff();
  c.V.col(1).array() -= floor;
  c.skeleton.offsets(0, 1) -= floor;
}

Character character_as_in_file(const Character& c) {
  Character out = c;
  if (c.rest_change.active()) {
    out.V = c.rest_change.file_vertices;
    out.skeleton = c.rest_change.file_skeleton;
    out.rest_joints = rest_joint_positions(out.skeleton);
    out.rest_change = {};
  }
  if (c.file_joint_names.size() == size_t(kMixamoJoints)) out.skeleton.names = c.file_joint_names;
  return out;
}

std::string pose_into_rest(Character& c, const Eigen::MatrixX4d& Q) {
  Matrix3dList R;
  Eigen::MatrixX3d P;
  forward_kinematics(c.skeleton, Q, c.skeleton.offsets.row(0), R, P);
  c.V = linear_blend_skinning(c.V, c.W, rest_joint_positions(c.skeleton), R, P);
  Eigen::MatrixX3d offsets(kMixamoJoints, 3);
  for (int k = 0; k < kMixamoJoints; ++k) {
    const int p = mixamo_parents()[size_t(k)];
    offsets.row(k) = P.row(k) - (p >= 0 ? Eigen::RowVector3d(P.row(p)) : Eigen::RowVector3d::Zero());
  }
  c.skeleton = make_mixamo_skeleton(offsets);
  c.warnings.clear();
  return finalize_character(c);
}

Eigen::MatrixX4d arms_lowered(double degrees) {
  Eigen::MatrixX4d Q = identity_rotations(1, kMixamoJoints);
  const double a = degrees * M_PI / 180;
  // The character faces +Z with its left arm along +X: lowering the left arm turns it about -Z.
  Q.row(LeftArm) = quat_to_row(Eigen::Quaterniond(Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitZ()))).transpose();
  Q.row(RightArm) = quat_to_row(Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()))).transpose();
  return Q;
}

}  // namespace geo
