// Closed test meshes with known answers, outward counter-clockwise triangles.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <map>
#include <vector>

namespace geo_test {

struct Mesh {
  Eigen::MatrixX3d V;
  Eigen::MatrixX3i F;
};

inline Mesh to_mesh(const std::vector<Eigen::Vector3d>& V, const std::vector<Eigen::Vector3i>& F) {
  Mesh m;
  m.V.resize(V.size(), 3);
  m.F.resize(F.size(), 3);
  for (size_t i = 0; i < V.size(); ++i) m.V.row(i) = V[i].transpose();
  for (size_t i = 0; i < F.size(); ++i) m.F.row(i) = F[i].transpose();
  return m;
}

// Unit-radius icosphere around the origin, `levels` subdivisions (20 * 4^levels triangles).
inline Mesh icosphere(int levels, double radius = 1.0) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> V = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& v : V) v.normalize();
  std::vector<Eigen::Vector3i> F = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto m = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      V.push_back((V[a] + V[b]).normalized());
      return mid[key] = static_cast<int>(V.size()) - 1;
    };
    std::vector<Eigen::Vector3i> G;
    for (const auto& f : F) {
      const int a = m(f[0], f[1]), b = m(f[1], f[2]), c = m(f[2], f[0]);
      G.push_back({f[0], a, c});
      G.push_back({f[1], b, a});
      G.push_back({f[2], c, b});
      G.push_back({a, b, c});
    }
    F = G;
  }
  for (auto& v : V) v *= radius;
  return to_mesh(V, F);
}

// The box [lo, hi], each face an n x n grid of quads split in two.
inline Mesh box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n = 1) {
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      const int base = static_cast<int>(V.size());
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          Eigen::Vector3d p;
          p[axis] = side ? hi[axis] : lo[axis];
          p[u] = lo[u] + (hi[u] - lo[u]) * i / n;
          p[w] = lo[w] + (hi[w] - lo[w]) * j / n;
          V.push_back(p);
        }
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const int a = base + i * (n + 1) + j, b = a + (n + 1), c = b + 1, d = a + 1;
          // (u, w, axis) is right-handed: counter-clockwise in (u, w) faces +axis.
          if (side) {
            F.push_back({a, b, c});
            F.push_back({a, c, d});
          } else {
            F.push_back({a, c, b});
            F.push_back({a, d, c});
          }
        }
    }
  return to_mesh(V, F);
}

// Torus around the z axis: major radius R, minor radius r.
inline Mesh torus(double R, double r, int nu = 48, int nv = 24) {
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
      V.push_back({(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
    }
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const int a = i * nv + j, b = ((i + 1) % nu) * nv + j, c = ((i + 1) % nu) * nv + (j + 1) % nv,
                d = i * nv + (j + 1) % nv;
      F.push_back({a, b, c});
      F.push_back({a, c, d});
    }
  return to_mesh(V, F);
}

// Drop the triangles whose centroid has z > zcut (a round hole in a sphere's cap).
inline Mesh cut_cap(const Mesh& m, double zcut) {
  std::vector<Eigen::Vector3i> F;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const double z = (m.V(m.F(f, 0), 2) + m.V(m.F(f, 1), 2) + m.V(m.F(f, 2), 2)) / 3;
    if (z <= zcut) F.push_back(m.F.row(f).transpose());
  }
  Mesh out;
  out.V = m.V;
  out.F.resize(F.size(), 3);
  for (size_t i = 0; i < F.size(); ++i) out.F.row(i) = F[i].transpose();
  return out;
}

}  // namespace geo_test
