#include "facecap/core/pick.h"

#include <limits>

namespace facecap {

std::optional<PickHit> PickVertex(const std::vector<Eigen::Vector3f>& positions,
                                  const std::vector<Eigen::Vector3i>& triangles, const Eigen::Vector3f& origin,
                                  const Eigen::Vector3f& direction) {
  const float dir_len = direction.norm();
  if (!(dir_len > 0)) return std::nullopt;
  const Eigen::Vector3f d = direction / dir_len;
  PickHit best;
  best.distance_mm = std::numeric_limits<float>::infinity();
  for (int i = 0; i < static_cast<int>(triangles.size()); ++i) {
    // Moller & Trumbore 1997: solve origin + s d = v0 + u e1 + v e2.
    const Eigen::Vector3f& v0 = positions[triangles[i][0]];
    const Eigen::Vector3f e1 = positions[triangles[i][1]] - v0;
    const Eigen::Vector3f e2 = positions[triangles[i][2]] - v0;
    const Eigen::Vector3f p = d.cross(e2);
    const float det = e1.dot(p);
    if (std::abs(det) < 1e-12f) continue;
    const float inv = 1.f / det;
    const Eigen::Vector3f s = origin - v0;
    const float u = s.dot(p) * inv;
    if (u < 0.f || u > 1.f) continue;
    const Eigen::Vector3f q = s.cross(e1);
    const float v = d.dot(q) * inv;
    if (v < 0.f || u + v > 1.f) continue;
    const float dist = e2.dot(q) * inv;
    if (dist <= 0.f || dist >= best.distance_mm) continue;
    best.distance_mm = dist;
    best.triangle = i;
    best.point_mm = origin + dist * d;
  }
  if (best.triangle < 0) return std::nullopt;
  float nearest = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    const int vi = triangles[best.triangle][k];
    const float dist = (positions[vi] - best.point_mm).squaredNorm();
    if (dist < nearest) {
      nearest = dist;
      best.vertex = vi;
    }
  }
  return best;
}

}  // namespace facecap
