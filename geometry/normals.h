// Face and vertex normals.
//
// Legend: V vertices, F triangles.   V  V x 3,  F  F x 3 (counter-clockwise seen from outside)
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace geo {

// F x 3 unit normals (v1 - v0) x (v2 - v0), normalised; zero rows for degenerate triangles.
Eigen::MatrixX3d face_normals(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F);

// V x 3 unit vertex normals: the sum of the incident faces' normals weighted by the corner
// angle (Thuermer and Wuethrich), which does not depend on how a region is triangulated.
// Vertices on no triangle get a zero row.
Eigen::MatrixX3d vertex_normals(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F);

}  // namespace geo
