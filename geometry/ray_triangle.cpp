#include "geometry/ray_triangle.h"

#include <cmath>

// Compiled with -ffp-contract=off (geometry/CMakeLists.txt): U, V, W must be exact negatives of
// the neighbour triangle's values for the shared edge, which fused multiply-adds would break.

namespace geo {

WatertightRay::WatertightRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d) : origin(o), direction(d) {
  // kz: the dimension where |d| is largest; kx, ky follow cyclically, swapped if d[kz] < 0 to
  // keep the winding (the sign only matters for facing, which we ignore, but keep it standard).
  d.cwiseAbs().maxCoeff(&kz);
  kx = (kz + 1) % 3;
  ky = (kx + 1) % 3;
  if (d[kz] < 0) std::swap(kx, ky);
  Sx = d[kx] / d[kz];
  Sy = d[ky] / d[kz];
  Sz = 1.0 / d[kz];
}

bool ray_triangle(const WatertightRay& r, const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
                  const Eigen::Vector3d& v2, double tmin, double tmax, double& t, Eigen::Vector3d& b) {
  const Eigen::Vector3d A = v0 - r.origin, B = v1 - r.origin, C = v2 - r.origin;
  const double Ax = A[r.kx] - r.Sx * A[r.kz], Ay = A[r.ky] - r.Sy * A[r.kz];
  const double Bx = B[r.kx] - r.Sx * B[r.kz], By = B[r.ky] - r.Sy * B[r.kz];
  const double Cx = C[r.kx] - r.Sx * C[r.kz], Cy = C[r.ky] - r.Sy * C[r.kz];
  double U = Cx * By - Cy * Bx;
  double V = Ax * Cy - Ay * Cx;
  double W = Bx * Ay - By * Ax;
  // Exactly zero edge functions are recomputed in higher precision, as the paper does.
  if (U == 0.0 || V == 0.0 || W == 0.0) {
    using L = long double;
    U = static_cast<double>(static_cast<L>(Cx) * By - static_cast<L>(Cy) * Bx);
    V = static_cast<double>(static_cast<L>(Ax) * Cy - static_cast<L>(Ay) * Cx);
    W = static_cast<double>(static_cast<L>(Bx) * Ay - static_cast<L>(By) * Ax);
  }
  if ((U < 0 || V < 0 || W < 0) && (U > 0 || V > 0 || W > 0)) return false;
  const double det = U + V + W;
  if (det == 0.0) return false;  // ray in the triangle's plane
  const double Az = r.Sz * A[r.kz], Bz = r.Sz * B[r.kz], Cz = r.Sz * C[r.kz];
  const double T = U * Az + V * Bz + W * Cz;
  const double inv = 1.0 / det;
  const double tt = T * inv;
  if (!(tt > tmin && tt < tmax)) return false;
  t = tt;
  b = Eigen::Vector3d(U * inv, V * inv, W * inv);
  return true;
}

}  // namespace geo
