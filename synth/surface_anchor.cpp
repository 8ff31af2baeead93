#include "synth/surface_anchor.h"

#include <cmath>

#include "geometry/segment_axes.h"

namespace synth {

using Eigen::Vector3d;

AnchorRig::AnchorRig(const geo::Character& c) : character(c), tree(c.V, c.F, c.face_part) {
  const int J = geo::kMixamoJoints;
  axis_start.resize(J);
  axis_end.resize(J);
  for (int b = 0; b < J; ++b) geo::bone_axis(c, b, axis_start[size_t(b)], axis_end[size_t(b)]);
}

SurfaceAnchor find_anchor(const AnchorRig& rig, const SemanticPoint& s) {
  SurfaceAnchor a;
  const Vector3d start = rig.axis_start[size_t(s.bone)], end = rig.axis_end[size_t(s.bone)];
  if ((end - start).norm() < 1e-9) return a;
  const Vector3d d = (end - start).normalized();
  Vector3d f = Vector3d::UnitZ();
  if (std::abs(f.dot(d)) > 0.95) f = Vector3d::UnitY();
  f = (f - f.dot(d) * d).normalized();
  const Vector3d dir = std::cos(s.phi) * f + std::sin(s.phi) * f.cross(d);
  const Vector3d origin = (1 - s.l) * start + s.l * end;
  const uint64_t mask = uint64_t(1) << int(geo::body_part_of_joint(s.bone));
  const geo::RayHit hit = rig.tree.closest_hit(origin, dir, mask);
  if (!hit.hit()) return a;
  a.face = hit.face;
  a.bary = hit.bary;
  const geo::Character& c = rig.character;
  for (int k = 0; k < 3; ++k) a.rest_position += hit.bary[k] * c.V.row(c.F(hit.face, k)).transpose();
  return a;
}

Vector3d skin_vertex(const geo::Character& c, int v, const geo::Matrix3dList& R, const Eigen::MatrixX3d& P) {
  Vector3d out = Vector3d::Zero();
  const Vector3d x = c.V.row(v).transpose();
  for (int j = 0; j < geo::kMixamoJoints; ++j) {
    const double w = c.W(v, j);
    if (w == 0) continue;
    out += w * (R[size_t(j)] * (x - c.rest_joints.row(j).transpose()) + P.row(j).transpose());
  }
  return out;
}

void posed_anchor(const geo::Character& c, const SurfaceAnchor& a, const geo::Matrix3dList& R, const Eigen::MatrixX3d& P,
                  Vector3d& position, Vector3d& normal) {
  Vector3d p[3];
  for (int k = 0; k < 3; ++k) p[k] = skin_vertex(c, c.F(a.face, k), R, P);
  position = a.bary[0] * p[0] + a.bary[1] * p[1] + a.bary[2] * p[2];
  normal = (p[1] - p[0]).cross(p[2] - p[0]).normalized();
}

}  // namespace synth
