#include "facecap/perform/surface_prior.h"

#include <cmath>
#include <map>

namespace facecap::perform {

Eigen::MatrixXd SurfaceSmoothnessGram(const face::FaceModel& face) {
  const Mesh& mesh = face.rest();
  const int n = mesh.VertexCount(), dofs = face.DofCount();
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(dofs, dofs);
  if (mesh.triangles.empty()) return gram;
  // Neighbours, mean edge lengths and the boundary (edges of one triangle).
  std::map<std::pair<int, int>, int> edge_use;
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) {
      const int a = t[e], b = t[(e + 1) % 3];
      ++edge_use[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<std::vector<int>> next(n);
  std::vector<double> h(n, 0.0);
  std::vector<char> interior(n, 1);
  for (const auto& [edge, uses] : edge_use) {
    const auto [a, b] = edge;
    next[a].push_back(b);
    next[b].push_back(a);
    const double len = (mesh.positions_mm[a] - mesh.positions_mm[b]).norm();
    h[a] += len;
    h[b] += len;
    if (uses != 2) interior[a] = interior[b] = 0;
  }
  std::vector<double> scale(n, 0.0);  // sqrt(A_v) * 4 / h^2
  for (int v = 0; v < n; ++v) {
    if (next[v].empty() || !interior[v]) continue;
    h[v] /= next[v].size();
    if (h[v] > 0) scale[v] = std::sqrt(std::sqrt(3.0) / 2.0) * h[v] * 4.0 / (h[v] * h[v]);
  }
  // Each DOF's unit field, dense, then its scaled Laplacian at every interior vertex (sparse).
  const face::Jaw& jaw = face.rig().jaw;
  const Eigen::Vector3d axis = jaw.axis.cast<double>().normalized(), hinge = jaw.hinge_mm.cast<double>();
  const Eigen::Vector3d slide = jaw.slide_mm_per_rad.cast<double>();
  std::vector<std::vector<std::pair<int, Eigen::Vector3d>>> laplace(dofs);
  std::vector<Eigen::Vector3d> field(n);
  std::vector<char> touched(n);
  for (int k = 0; k < dofs; ++k) {
    std::fill(field.begin(), field.end(), Eigen::Vector3d::Zero());
    std::fill(touched.begin(), touched.end(), 0);
    const std::vector<int>& affected = face.AffectedVertices(k);
    if (k == face.JawDof()) {
      for (int v : affected) {
        const Eigen::Vector3d p = mesh.positions_mm[v].cast<double>();
        field[v] = face.JawWeights()[v] * (slide + axis.cross(p - hinge));
      }
    } else {
      const auto& d = face.UnitDisplacements(k);
      for (size_t i = 0; i < affected.size(); ++i) field[affected[i]] = d[i].cast<double>();
    }
    for (int v : affected) {
      touched[v] = 1;
      for (int w : next[v]) touched[w] = 1;
    }
    for (int v = 0; v < n; ++v) {
      if (!touched[v] || scale[v] == 0.0) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (int w : next[v]) mean += field[w];
      const Eigen::Vector3d l = scale[v] * (mean / static_cast<double>(next[v].size()) - field[v]);
      if (l.squaredNorm() > 0) laplace[k].push_back({v, l});
    }
  }
  for (int k = 0; k < dofs; ++k) {
    std::fill(field.begin(), field.end(), Eigen::Vector3d::Zero());
    for (const auto& [v, l] : laplace[k]) field[v] = l;
    for (int j = k; j < dofs; ++j) {
      double dot = 0;
      for (const auto& [v, l] : laplace[j]) dot += field[v].dot(l);
      gram(k, j) = gram(j, k) = dot;
    }
  }
  return gram;
}

}  // namespace facecap::perform
