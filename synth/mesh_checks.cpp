#include "synth/mesh_checks.h"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <numeric>
#include <sstream>
#include <unordered_map>
#include <vector>

namespace synth {

std::string MeshTopology::summary() const {
  std::ostringstream s;
  s << vertices << " vertices, " << edges << " edges, " << faces << " triangles, Euler characteristic " << euler
    << ", " << components << " component(s), " << boundary_edges << " boundary, " << nonmanifold_edges
    << " non-manifold and " << misoriented_edges << " misoriented edge(s), " << nonmanifold_vertices
    << " non-manifold vertex(es), " << degenerate_faces << " degenerate triangle(s), signed volume " << signed_volume;
  return s.str();
}

MeshTopology mesh_topology(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F) {
  MeshTopology t;
  const int nV = int(V.rows()), nF = int(F.rows());
  t.faces = nF;
  // Directed edge counts keyed by (a, b).
  std::unordered_map<uint64_t, int> directed;
  directed.reserve(size_t(3 * nF));
  auto key = [](int a, int b) { return (uint64_t(uint32_t(a)) << 32) | uint32_t(b); };
  std::vector<int> parent(static_cast<size_t>(nF));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[size_t(x)] != x) x = parent[size_t(x)] = parent[size_t(parent[size_t(x)])];
    return x;
  };
  std::unordered_map<uint64_t, int> edge_face;  // undirected edge -> a face on it
  std::vector<uint8_t> used(size_t(nV), 0);
  for (int f = 0; f < nF; ++f) {
    const int a = F(f, 0), b = F(f, 1), c = F(f, 2);
    if (a == b || b == c || a == c) ++t.degenerate_faces;
    const Eigen::Vector3d p = V.row(a), q = V.row(b), r = V.row(c);
    t.signed_volume += p.dot(q.cross(r)) / 6.0;
    for (int k = 0; k < 3; ++k) {
      const int u = F(f, k), w = F(f, (k + 1) % 3);
      used[size_t(u)] = 1;
      ++directed[key(u, w)];
      const uint64_t ek = key(std::min(u, w), std::max(u, w));
      auto it = edge_face.find(ek);
      if (it == edge_face.end())
        edge_face.emplace(ek, f);
      else
        parent[size_t(find(f))] = find(it->second);
    }
  }
  for (const auto& [ek, f] : edge_face) {
    (void)f;
    const int a = int(ek >> 32), b = int(ek & 0xffffffffu);
    auto get = [&](int u, int w) {
      auto it = directed.find(key(u, w));
      return it == directed.end() ? 0 : it->second;
    };
    const int ab = get(a, b), ba = get(b, a), total = ab + ba;
    ++t.edges;
    if (total == 1) ++t.boundary_edges;
    else if (total > 2) ++t.nonmanifold_edges;
    else if (ab != 1) ++t.misoriented_edges;
  }
  for (int v = 0; v < nV; ++v) (used[size_t(v)] ? t.vertices : t.unused_vertices)++;
  for (int f = 0; f < nF; ++f)
    if (find(f) == f) ++t.components;
  t.euler = t.vertices - t.edges + t.faces;

  // Vertex manifoldness: around each vertex, the triangles must form one fan, i.e. the link
  // edges (opposite each corner) must form one connected chain.
  std::vector<std::vector<std::pair<int, int>>> link(static_cast<size_t>(nV));
  for (int f = 0; f < nF; ++f)
    for (int k = 0; k < 3; ++k) link[size_t(F(f, k))].emplace_back(F(f, (k + 1) % 3), F(f, (k + 2) % 3));
  for (int v = 0; v < nV; ++v) {
    auto& L = link[size_t(v)];
    if (L.empty()) continue;
    // Union-find over the link's vertices.
    std::unordered_map<int, int> up;
    std::function<int(int)> root = [&](int x) {
      auto it = up.find(x);
      if (it == up.end() || it->second == x) return x;
      return it->second = root(it->second);
    };
    for (auto [a, b] : L) {
      up.emplace(a, a);
      up.emplace(b, b);
      up[root(a)] = root(b);
    }
    int roots = 0;
    for (auto& [x, p] : up)
      if (root(x) == x) ++roots;
    (void)0;
    if (roots != 1) ++t.nonmanifold_vertices;
  }
  return t;
}

}  // namespace synth
