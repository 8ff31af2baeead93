// Ray-triangle intersection, watertight (Woop, Benthin and Wald, "Watertight Ray/Triangle
// Intersection", JCGT 2013): the ray is sheared so it runs along +z, and the edge functions are
// evaluated in 2-D; a ray through a shared edge or vertex hits at least one of the triangles
// (no leaks between neighbours), which Moller-Trumbore with an epsilon does not guarantee.
// Both facings count (docs/DESIGN.md: back-facing hits count).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <limits>

namespace geo {

// Per-ray constants of the watertight test; build once per ray.
struct WatertightRay {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;
  int kx = 0, ky = 1, kz = 2;
  double Sx = 0, Sy = 0, Sz = 1;
  WatertightRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d);
};

// Hit when tmin < t < tmax. p = b[0] v0 + b[1] v1 + b[2] v2 with b summing to one; t is in units
// of |d| (t = distance when d is unit).
bool ray_triangle(const WatertightRay& ray, const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                  const Eigen::Vector3d& v2, double tmin, double tmax, double& t, Eigen::Vector3d& b);

inline bool ray_triangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& v0,
                         const Eigen::Vector3d& v1, const Eigen::Vector3d& v2, double tmin, double tmax, double& t,
                         Eigen::Vector3d& b) {
  return ray_triangle(WatertightRay(o, d), v0, v1, v2, tmin, tmax, t, b);
}

// A closest-hit answer: the triangle (-1: none), barycentrics on (v0, v1, v2), the distance t.
struct RayHit {
  int face = -1;
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d bary = Eigen::Vector3d::Zero();
  bool hit() const { return face >= 0; }
};

}  // namespace geo
