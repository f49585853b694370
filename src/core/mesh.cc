#include "facecap/core/mesh.h"

#include <algorithm>
#include <map>

namespace facecap {

void ComputeVertexNormals(const std::vector<Eigen::Vector3f>& positions, const std::vector<Eigen::Vector3i>& triangles,
                          std::vector<Eigen::Vector3f>* normals) {
  normals->assign(positions.size(), Eigen::Vector3f::Zero());
  for (const auto& t : triangles) {
    // The cross product's length is twice the area: an area-weighted sum.
    const Eigen::Vector3f n = (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]);
    for (int k = 0; k < 3; ++k) (*normals)[t[k]] += n;
  }
  for (auto& n : *normals) {
    const float len = n.norm();
    n = len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ();
  }
}

std::vector<Eigen::Vector3f> ComputeVertexNormals(const Mesh& mesh) {
  std::vector<Eigen::Vector3f> normals;
  ComputeVertexNormals(mesh.positions_mm, mesh.triangles, &normals);
  return normals;
}

Bounds ComputeBounds(const std::vector<Eigen::Vector3f>& positions) {
  Bounds b;
  if (positions.empty()) return b;
  b.min = b.max = positions[0];
  for (const auto& p : positions) {
    b.min = b.min.cwiseMin(p);
    b.max = b.max.cwiseMax(p);
  }
  return b;
}

std::vector<std::pair<int, int>> UniqueEdges(const std::vector<Eigen::Vector3i>& triangles) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(triangles.size() * 3);
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

TopologyReport AnalyseTopology(const Mesh& mesh) {
  // For each undirected edge: how many triangles use it, and how many traverse it a -> b (a < b).
  std::map<std::pair<int, int>, std::pair<int, int>> uses;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      auto& u = uses[{std::min(a, b), std::max(a, b)}];
      ++u.first;
      if (a < b) ++u.second;
    }
  TopologyReport r;
  r.edge_count = static_cast<int>(uses.size());
  for (const auto& [edge, u] : uses) {
    if (u.first == 1) ++r.boundary_edges;
    if (u.first > 2) ++r.non_manifold_edges;
    if (u.first == 2 && u.second != 1) ++r.inconsistent_edges;
  }
  return r;
}

}  // namespace facecap
