#include "geometry/reproportion.h"

#include <cmath>
#include <stdexcept>

namespace geo {

namespace {

struct BoneScale {
  double length = 1, girth = 1;
};

// Per joint: the length scale of the offset that ends at it (`offset`), and its bone's length
// and girth scales (`bone`), from the proportions (see reproportion.h).
void joint_scales(const Proportions& p, std::array<double, kMixamoJoints>& offset,
                  std::array<BoneScale, kMixamoJoints>& bone) {
  offset.fill(1);
  for (int j : {Spine, Spine1, Spine2, Neck}) offset[j] = p.torso;
  offset[Head] = p.neck;
  for (int j : {LeftShoulder, RightShoulder, LeftArm, RightArm}) offset[j] = p.shoulders;
  for (int j : {LeftForeArm, RightForeArm, LeftHand, RightHand}) offset[j] = p.arms;
  for (int j : {LeftUpLeg, RightUpLeg, LeftLeg, RightLeg, LeftFoot, RightFoot}) offset[j] = p.legs;
  for (int j : {LeftToeBase, RightToeBase}) offset[j] = p.feet;
  for (int j : {Hips, Spine, Spine1, Spine2}) bone[j] = {p.torso, p.torso_girth};
  bone[Neck] = {p.neck, p.head};
  bone[Head] = {p.head, p.head};
  for (int j : {LeftShoulder, RightShoulder}) bone[j] = {p.shoulders, p.limb_girth};
  for (int j : {LeftArm, RightArm, LeftForeArm, RightForeArm, LeftUpLeg, RightUpLeg, LeftLeg, RightLeg})
    bone[j] = {j == LeftUpLeg || j == RightUpLeg || j == LeftLeg || j == RightLeg ? p.legs : p.arms, p.limb_girth};
  for (int j : {LeftHand, RightHand}) bone[j] = {p.hands, p.hands};
  for (int j : {LeftFoot, RightFoot, LeftToeBase, RightToeBase}) bone[j] = {p.feet, p.feet};
}

// The bone direction of joint j at rest: to its main child, or for a leaf from its parent.
Eigen::Vector3d bone_direction(const Eigen::MatrixX3d& X, const std::vector<int>& parents, int j) {
  static const std::array<int, kMixamoJoints> child = {
      Spine,    Spine1, Spine2,   Neck, Head, -1,  LeftLeg,     LeftFoot,     LeftToeBase, -1,       RightLeg,
      RightFoot, RightToeBase, -1, LeftArm, LeftForeArm, LeftHand, -1, RightArm, RightForeArm, RightHand, -1};
  const Eigen::Vector3d d = child[size_t(j)] >= 0 ? Eigen::Vector3d(X.row(child[size_t(j)]) - X.row(j))
                                                 : Eigen::Vector3d(X.row(j) - X.row(parents[size_t(j)]));
  const double n = d.norm();
  return n > 1e-12 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::UnitY();
}

}  // namespace

Character reproportion(const Character& c, const Proportions& given, const std::string& suffix) {
  if (c.skeleton.offsets.rows() != kMixamoJoints || c.W.cols() != kMixamoJoints)
    throw std::invalid_argument("reproportion: " + c.name + " is not a 22-joint character");
  Proportions p = given;
  const char* names[] = {"torso", "neck", "shoulders", "arms", "legs", "torso_girth", "limb_girth", "head", "hands", "feet"};
  int k = 0;
  for (double* v : p.values()) {
    if (!(*v > 0 && std::isfinite(*v)))
      throw std::invalid_argument(std::string("reproportion: the ") + names[k] + " scale is " + std::to_string(*v) +
                                  ", not a positive number");
    ++k;
  }
  std::array<double, kMixamoJoints> offset_scale;
  std::array<BoneScale, kMixamoJoints> bone;
  joint_scales(p, offset_scale, bone);
  Character out = c;
  out.name = c.name + suffix;
  for (int j = 1; j < kMixamoJoints; ++j) out.skeleton.offsets.row(j) *= offset_scale[size_t(j)];
  const Eigen::MatrixX3d X = rest_joint_positions(c.skeleton), Xn = rest_joint_positions(out.skeleton);
  std::array<Eigen::Matrix3d, kMixamoJoints> S;
  for (int j = 0; j < kMixamoJoints; ++j) {
    const Eigen::Vector3d d = bone_direction(X, c.skeleton.parents, j);
    const Eigen::Matrix3d along = d * d.transpose();
    S[size_t(j)] = bone[size_t(j)].length * along + bone[size_t(j)].girth * (Eigen::Matrix3d::Identity() - along);
  }
  for (Eigen::Index v = 0; v < c.V.rows(); ++v) {
    Eigen::Vector3d moved = Eigen::Vector3d::Zero();
    const Eigen::Vector3d x = c.V.row(v).transpose();
    for (int j = 0; j < kMixamoJoints; ++j) {
      const double w = c.W(v, j);
      if (w != 0) moved += w * (Xn.row(j).transpose() + S[size_t(j)] * (x - X.row(j).transpose()));
    }
    out.V.row(v) = moved.transpose();
  }
  // Stand on the old floor: shift the mesh and the root by the change of the lowest vertex.
  const double lift = c.V.col(1).minCoeff() - out.V.col(1).minCoeff();
  out.V.col(1).array() += lift;
  out.skeleton.offsets(0, 1) += lift;
  const std::string error = finalize_character(out);
  if (!error.empty()) throw std::invalid_argument("reproportion: " + out.name + ": " + error);
  return out;
}

}  // namespace geo
