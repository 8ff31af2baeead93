// Topology and orientation of a triangle mesh: what "one closed, manifold, outward-oriented
// surface" means, measured.
//
// Legend: V vertices, F triangles.   V  V x 3,  F  F x 3
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>

namespace synth {

struct MeshTopology {
  int vertices = 0;            // vertices used by at least one triangle
  int unused_vertices = 0;     // vertices on no triangle
  int edges = 0;               // undirected edges
  int faces = 0;
  int euler = 0;               // vertices - edges + faces (2 for one closed genus-0 surface)
  int boundary_edges = 0;      // edges on one triangle
  int nonmanifold_edges = 0;   // edges on three or more triangles
  int misoriented_edges = 0;   // edges on two triangles that traverse it the same way
  int nonmanifold_vertices = 0;  // vertices whose triangles do not form one fan
  int degenerate_faces = 0;    // triangles repeating a vertex
  int components = 0;          // connected components (through shared edges)
  double signed_volume = 0;    // sum over triangles of v0 . (v1 x v2) / 6: positive if outward
  // True for one closed, edge- and vertex-manifold, consistently oriented component.
  bool closed_manifold() const {
    return boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0 && nonmanifold_vertices == 0 &&
           degenerate_faces == 0 && components == 1;
  }
  std::string summary() const;
};

MeshTopology mesh_topology(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F);

}  // namespace synth
