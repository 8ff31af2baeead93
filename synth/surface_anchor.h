// Semantic surface points: a place on a character's body named the same way on every
// character, so that a contact target found on one body can be re-expressed on another.
//
// The naming is the semantic coordinate of meshret/sensors.h (docs/DESIGN.md section 1), written
// again here on geometry/ primitives because synth/ depends on geometry/ only: bone b, a
// position l along its axis, an angle phi around it. The ray leaves (1 - l) x_b + l x_end in
// direction cos(phi) f + sin(phi) (f x d), d the bone's direction, f the forward axis (+Z, or +Y
// where |cos(f, d)| > 0.95) made orthogonal to d; its closest hit on the triangles of b's body
// part is the point. The axis ends at the bone's child (Spine2 -> Neck, Hips -> Spine, Foot ->
// ToeBase); a leaf (Head, hands, toe bases) continues its parent-to-joint direction up to its
// segment's farthest vertex.
//
// The point moves with the skin: it is fixed on its triangle (barycentric coordinates) and
// posed with the triangle's three skinned vertices, so it stays exactly on the posed mesh.
//
// Legend: J = 22 joints.
#pragma once

#include "geometry/aabb_tree.h"
#include "geometry/character.h"
#include "geometry/forward_kinematics.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace synth {

struct SemanticPoint {
  int bone = 0;    // joint index
  double l = 0.5;  // along the axis, [0, 1]
  double phi = 0;  // around it, radians
};

struct SurfaceAnchor {
  int face = -1;                                     // -1: the ray missed the part
  Eigen::Vector3d bary = Eigen::Vector3d::Zero();    // on F(face, 0..2)
  Eigen::Vector3d rest_position = Eigen::Vector3d::Zero();
  bool valid() const { return face >= 0; }
};

// A character with its ray-casting tree (triangles labelled by body part).
struct AnchorRig {
  explicit AnchorRig(const geo::Character& c);
  const geo::Character& character;
  geo::AabbTree tree;
  std::vector<Eigen::Vector3d> axis_start, axis_end;  // J bone axes in the rest pose
};

SurfaceAnchor find_anchor(const AnchorRig& rig, const SemanticPoint& s);

// The anchor on the mesh posed by one frame's world rotations R (J) and positions P (J x 3):
// position and outward unit normal of the posed triangle.
void posed_anchor(const geo::Character& c, const SurfaceAnchor& a, const geo::Matrix3dList& R, const Eigen::MatrixX3d& P,
                  Eigen::Vector3d& position, Eigen::Vector3d& normal);

// One rest vertex skinned by one frame (the LBS of geometry/skinning.h for a single vertex).
Eigen::Vector3d skin_vertex(const geo::Character& c, int v, const geo::Matrix3dList& R, const Eigen::MatrixX3d& P);

}  // namespace synth
