#include "synth/contour_grid.h"

#include <algorithm>
#include <array>
#include <stdexcept>

namespace synth {

namespace {

// Cube corners are numbered dx + 2 dy + 4 dz. The six faces, each listing its corners
// counter-clockwise seen from outside the cube.
constexpr int kFaces[6][4] = {
    {0, 4, 6, 2},  // x = 0
    {1, 3, 7, 5},  // x = 1
    {0, 1, 5, 4},  // y = 0
    {2, 6, 7, 3},  // y = 1
    {0, 2, 3, 1},  // z = 0
    {4, 5, 7, 6},  // z = 1
};

}  // namespace

void contour_grid(const ScalarGrid& g, Eigen::MatrixX3d& Vout, Eigen::MatrixX3i& Fout) {
  if (g.nx < 2 || g.ny < 2 || g.nz < 2 || g.values.size() != size_t(g.nx) * g.ny * g.nz)
    throw std::invalid_argument("contour_grid: the grid needs at least 2 samples per axis and nx*ny*nz values");
  const size_t N = g.values.size();
  auto index = [&](int i, int j, int k) { return size_t(i) + size_t(g.nx) * (size_t(j) + size_t(g.ny) * size_t(k)); };
  auto inside = [&](size_t s) { return g.values[s] < 0; };

  // One vertex per sign-changing grid edge, numbered by (lower sample, axis).
  std::vector<int> edge_vertex(3 * N, -1);
  std::vector<Eigen::Vector3d> V;
  const int step[3] = {1, g.nx, g.nx * g.ny};
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const size_t s = index(i, j, k);
        const int ijk[3] = {i, j, k}, n[3] = {g.nx, g.ny, g.nz};
        for (int a = 0; a < 3; ++a) {
          if (ijk[a] + 1 >= n[a]) continue;
          const size_t s1 = s + size_t(step[a]);
          if (inside(s) == inside(s1)) continue;
          const double f0 = g.values[s], f1 = g.values[s1];
          const double t = std::clamp(f0 / (f0 - f1), 0.02, 0.98);
          Eigen::Vector3d p = g.position(i, j, k);
          p[a] += t * g.spacing;
          edge_vertex[3 * s + a] = int(V.size());
          V.push_back(p);
        }
      }

  std::vector<Eigen::Vector3i> F;
  F.reserve(2 * V.size());
  for (int k = 0; k + 1 < g.nz; ++k)
    for (int j = 0; j + 1 < g.ny; ++j)
      for (int i = 0; i + 1 < g.nx; ++i) {
        std::array<size_t, 8> c;
        int count_in = 0;
        for (int q = 0; q < 8; ++q) {
          c[q] = index(i + (q & 1), j + ((q >> 1) & 1), k + ((q >> 2) & 1));
          count_in += inside(c[q]);
        }
        if (count_in == 0 || count_in == 8) continue;
        // The vertex on the cube edge between corners a and b (adjacent).
        auto crossing = [&](int a, int b) {
          const int lo = std::min(a, b), axis = (a ^ b) == 1 ? 0 : ((a ^ b) == 2 ? 1 : 2);
          return edge_vertex[3 * c[lo] + axis];
        };
        // next[v] = the loop successor of crossing vertex v within this cube.
        std::array<std::pair<int, int>, 12> seg;  // (from, to)
        int nseg = 0;
        for (const auto& face : kFaces) {
          // Crossings in counter-clockwise order, each marked entering (outside -> inside) or leaving.
          int xs[4], nx = 0;
          bool entering[4];
          for (int e = 0; e < 4; ++e) {
            const int a = face[e], b = face[(e + 1) & 3];
            if (inside(c[a]) == inside(c[b])) continue;
            xs[nx] = crossing(a, b);
            entering[nx] = inside(c[b]);
            ++nx;
          }
          if (nx == 0) continue;
          // Inside on the right of each segment (seen from outside the cube) makes the loops,
          // and so the triangles, counter-clockwise seen from outside the surface. Each
          // entering crossing is joined to the next leaving one, or, when the face's two inside
          // corners are connected through its centre, to the previous one.
          bool connected = false;
          if (nx == 4) {
            double mean = 0;
            for (int e = 0; e < 4; ++e) mean += g.values[c[face[e]]];
            connected = mean < 0;
          }
          for (int e = 0; e < nx; ++e) {
            if (!entering[e]) continue;
            const int other = connected ? (e + nx - 1) % nx : (e + 1) % nx;
            seg[nseg++] = {xs[e], xs[other]};
          }
        }
        // Chain the segments into loops.
        std::array<bool, 12> used{};
        for (int s0 = 0; s0 < nseg; ++s0) {
          if (used[s0]) continue;
          std::array<int, 12> loop;
          int n = 0;
          int cur = s0;
          while (!used[cur]) {
            used[cur] = true;
            loop[n++] = seg[cur].first;
            const int to = seg[cur].second;
            int nxt = -1;
            for (int s1 = 0; s1 < nseg; ++s1)
              if (seg[s1].first == to) nxt = s1;
            if (nxt < 0) throw std::logic_error("contour_grid: open loop in a cube");
            cur = nxt;
          }
          if (cur != s0 || n < 3) throw std::logic_error("contour_grid: malformed loop in a cube");
          if (n == 3) {
            F.emplace_back(loop[0], loop[1], loop[2]);
          } else if (n == 4) {
            if ((V[loop[0]] - V[loop[2]]).squaredNorm() <= (V[loop[1]] - V[loop[3]]).squaredNorm()) {
              F.emplace_back(loop[0], loop[1], loop[2]);
              F.emplace_back(loop[0], loop[2], loop[3]);
            } else {
              F.emplace_back(loop[1], loop[2], loop[3]);
              F.emplace_back(loop[1], loop[3], loop[0]);
            }
          } else {
            Eigen::Vector3d m = Eigen::Vector3d::Zero();
            for (int q = 0; q < n; ++q) m += V[loop[q]];
            const int centre = int(V.size());
            V.push_back(m / n);
            for (int q = 0; q < n; ++q) F.emplace_back(centre, loop[q], loop[(q + 1) % n]);
          }
        }
      }

  Vout.resize(Eigen::Index(V.size()), 3);
  for (size_t v = 0; v < V.size(); ++v) Vout.row(Eigen::Index(v)) = V[v].transpose();
  Fout.resize(Eigen::Index(F.size()), 3);
  for (size_t f = 0; f < F.size(); ++f) Fout.row(Eigen::Index(f)) = F[f].transpose();
}

}  // namespace synth
