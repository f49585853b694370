// Vertex picking by ray casting against the mesh, on the CPU (no GPU read-back).
#pragma once

#include <optional>

#include "facecap/core/mesh.h"

namespace facecap {

// The first surface point a ray meets, and the vertex of that triangle nearest to it.
struct PickHit {
  int triangle = -1;
  int vertex = -1;
  float distance_mm = 0.f;   // along the ray, from its origin
  Eigen::Vector3f point_mm;  // where the ray meets the surface
};

// Casts a ray (origin, direction in mesh coordinates; direction need not be unit) against every
// triangle (Moller & Trumbore 1997), both sides. Returns nullopt when it misses or the direction is 0.
std::optional<PickHit> PickVertex(const std::vector<Eigen::Vector3f>& positions_mm,
                                  const std::vector<Eigen::Vector3i>& triangles, const Eigen::Vector3f& ray_origin_mm,
                                  const Eigen::Vector3f& ray_direction);

}  // namespace facecap
