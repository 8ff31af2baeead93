// Polygonising the zero set of a scalar field sampled on a regular grid, into one closed,
// manifold, consistently oriented triangle mesh.
//
// Legend: V vertices, F triangles; the grid has nx * ny * nz samples, index i + nx * (j + ny * k).
//
// The method is marching cubes derived at run time instead of read from a case table: every
// cube face is contoured on its own (marching squares; a face whose diagonal corners agree is
// resolved by the sign of the mean of its four values, a rule that reads the same from both
// cubes sharing the face), the face segments are chained into closed loops per cube and every
// loop is triangulated (one triangle, a quadrilateral split along its shorter diagonal, or a
// fan around an added centroid vertex for five or more corners). Because neighbouring cubes
// agree on every face, each mesh edge lies on exactly two triangles, traversed in opposite
// directions. Samples with value >= 0 count as outside, so no vertex falls exactly on a sample
// and the surface is a 2-manifold; crossings are kept 2 % of a cell away from the samples so
// that no two vertices coincide.
//
// Orientation: the field is negative inside; triangles are counter-clockwise seen from outside
// (normals point towards increasing values).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace synth {

struct ScalarGrid {
  int nx = 0, ny = 0, nz = 0;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // position of sample (0, 0, 0)
  double spacing = 1;                                 // cell size
  std::vector<double> values;                         // nx * ny * nz, x fastest

  double at(int i, int j, int k) const { return values[size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * size_t(k))]; }
  Eigen::Vector3d position(int i, int j, int k) const { return origin + spacing * Eigen::Vector3d(i, j, k); }
};

// The zero set of the grid. Samples on the grid's outer layer should be positive (outside), or
// the surface is open where it meets the grid's boundary.
void contour_grid(const ScalarGrid& grid, Eigen::MatrixX3d& V, Eigen::MatrixX3i& F);

}  // namespace synth
