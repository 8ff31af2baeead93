// Tangent frames at surface points (docs/DESIGN.md section 5, "Tangent frame").
//
// Legend: V vertices, F triangles.
//   V  V x 3,  F  F x 3,  N  V x 3 unit vertex normals (vertex_normals), may be empty
//
// t = [t1 t2 n]: n the outward normal at the point (barycentric interpolation of N over the
// triangle, normalised; the face normal where N is empty or the interpolation vanishes), t1 the
// bone direction projected onto the tangent plane and normalised, t2 = n x t1. The frame is
// orthonormal and right-handed (det = +1). Where the bone direction is (nearly) parallel to n,
// t1 comes from the fallback direction instead (default +Y, then +X).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace geo {

// The point b0 v0 + b1 v1 + b2 v2 of triangle f.
Eigen::Vector3d surface_point(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, int f, const Eigen::Vector3d& b);

// The normal used by surface_frame at (f, b).
Eigen::Vector3d surface_normal(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::MatrixX3d& N, int f,
                               const Eigen::Vector3d& b);

Eigen::Matrix3d surface_frame(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const Eigen::MatrixX3d& N, int f,
                              const Eigen::Vector3d& b, const Eigen::Vector3d& bone_direction,
                              const Eigen::Vector3d& fallback = Eigen::Vector3d::UnitY());

// The frame from a normal and a bone direction alone (the same rules).
Eigen::Matrix3d tangent_frame(const Eigen::Vector3d& normal, const Eigen::Vector3d& bone_direction,
                              const Eigen::Vector3d& fallback = Eigen::Vector3d::UnitY());

}  // namespace geo
