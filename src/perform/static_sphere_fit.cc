#include "facecap/perform/static_sphere_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "facecap/core/error.h"

namespace facecap::perform {

bool StaticSphereFitOptions::IsValid(std::string* error) const {
  if (!(reach >= 1.0) || !std::isfinite(reach)) {
    if (error) *error = "reach must be a finite number >= 1";
    return false;
  }
  if (!(margin_mm >= 0) || !std::isfinite(margin_mm)) {
    if (error) *error = "margin_mm must be a finite number >= 0";
    return false;
  }
  return true;
}

std::vector<int> ConnectedParts(const Mesh& mesh, int* parts) {
  const int n = mesh.VertexCount();
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&parent](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    for (int k = 0; k < 3; ++k)
      if (t(k) < 0 || t(k) >= n)
        throw Error("connected parts: triangle " + std::to_string(i) + " names vertex " + std::to_string(t(k)) +
                    " of a mesh with " + std::to_string(n) + " vertices");
    for (int k = 0; k < 3; ++k) parent[find(t(k))] = find(t((k + 1) % 3));
  }
  std::vector<int> label(n, -1), id_of_root(n, -1);
  int count = 0;
  for (int v = 0; v < n; ++v) {
    const int r = find(v);
    if (id_of_root[r] < 0) id_of_root[r] = count++;
    label[v] = id_of_root[r];
  }
  if (parts) *parts = count;
  return label;
}

std::vector<StaticSphereFit> FitStaticSpheresToMesh(face::MuscleRig* rig, const Mesh& target,
                                                    const StaticSphereFitOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("static sphere fit: " + why);
  if (!rig) throw Error("static sphere fit: no rig given");
  if (target.VertexCount() == 0) throw Error("static sphere fit: the target mesh has no vertices");
  int parts = 0;
  const std::vector<int> part = ConnectedParts(target, &parts);
  std::vector<StaticSphereFit> out;
  for (face::StaticSphere& s : rig->static_spheres) {
    // Each part's nearest and farthest vertex from the centre.
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> near_mm(parts, inf), far_mm(parts, 0.0);
    for (int v = 0; v < target.VertexCount(); ++v) {
      const double d = (target.positions_mm[v] - s.centre_mm).norm();
      near_mm[part[v]] = std::min(near_mm[part[v]], d);
      far_mm[part[v]] = std::max(far_mm[part[v]], d);
    }
    // The sphere's parts (eyeball shells): wholly within reach of the warped radius.
    std::vector<char> pinned(parts, 0);
    double far_pinned = -1, near_free = inf;
    for (int c = 0; c < parts; ++c) {
      pinned[c] = far_mm[c] < options.reach * s.radius_mm;
      if (pinned[c])
        far_pinned = std::max(far_pinned, far_mm[c]);
      else
        near_free = std::min(near_free, near_mm[c]);
    }
    double radius;
    if (far_pinned >= 0) {
      // As the default rig: the eyeball and the skin resting on it (within the margin) stay put.
      radius = far_pinned + options.margin_mm;
    } else {
      // No eyeball here: pin nothing (just short of the nearest skin; Validate wants a radius > 0).
      radius =
          std::min(s.radius_mm, near_free > 2.0 * options.margin_mm ? near_free - options.margin_mm : 0.5 * near_free);
      radius = std::max(radius, 1e-6);
    }
    StaticSphereFit fit;
    fit.name = s.name;
    fit.warped_radius_mm = s.radius_mm;
    fit.radius_mm = radius;
    for (int c = 0; c < parts; ++c) fit.pinned_parts += pinned[c];
    for (int v = 0; v < target.VertexCount(); ++v)
      fit.pinned_vertices += (target.positions_mm[v] - s.centre_mm).norm() < radius;
    s.radius_mm = radius;
    out.push_back(fit);
  }
  return out;
}

}  // namespace facecap::perform
