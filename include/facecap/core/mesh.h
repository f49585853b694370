// A triangle mesh as the core library uses it: positions in millimetres, +Y up, +Z out of the face.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products, used with every mesh
#include <vector>

namespace facecap {

// Axis-aligned bounds of a point set, mm.
struct Bounds {
  Eigen::Vector3f min = Eigen::Vector3f::Constant(0.f);
  Eigen::Vector3f max = Eigen::Vector3f::Constant(0.f);
  Eigen::Vector3f Size() const { return max - min; }
  Eigen::Vector3f Centre() const { return 0.5f * (min + max); }
};

// A triangle mesh: vertex positions (mm) and counter-clockwise triangles (outward normals).
struct Mesh {
  std::vector<Eigen::Vector3f> positions_mm;
  std::vector<Eigen::Vector3i> triangles;

  int VertexCount() const { return static_cast<int>(positions_mm.size()); }
  int TriangleCount() const { return static_cast<int>(triangles.size()); }
};

// Area-weighted unit vertex normals; a vertex on no triangle gets +Z.
std::vector<Eigen::Vector3f> ComputeVertexNormals(const Mesh& mesh);
// Same, for deformed positions sharing the mesh's triangles (per frame, no allocation if sized).
void ComputeVertexNormals(const std::vector<Eigen::Vector3f>& positions_mm,
                          const std::vector<Eigen::Vector3i>& triangles, std::vector<Eigen::Vector3f>* normals);

// Bounds of the mesh's vertices; all zero for an empty mesh.
Bounds ComputeBounds(const std::vector<Eigen::Vector3f>& positions_mm);

// Undirected edges (a < b), each once, sorted.
std::vector<std::pair<int, int>> UniqueEdges(const std::vector<Eigen::Vector3i>& triangles);

// Topology report used by tests and the loader: counts of boundary and non-manifold edges, and
// edges whose two triangles traverse them in the same direction (inconsistent orientation).
struct TopologyReport {
  int edge_count = 0;
  int boundary_edges = 0;
  int non_manifold_edges = 0;
  int inconsistent_edges = 0;
  bool IsManifold() const { return non_manifold_edges == 0; }
  bool IsConsistentlyOriented() const { return inconsistent_edges == 0; }
};
TopologyReport AnalyseTopology(const Mesh& mesh);

}  // namespace facecap
