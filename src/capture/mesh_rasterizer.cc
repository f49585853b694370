#include "mesh_rasterizer.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace facecap::capture_internal {

void RasterBuffers::Reset(int width, int height, const Eigen::Vector3d& bg) {
  colour.create(height, width, CV_32FC3);
  colour.setTo(cv::Scalar(bg.x(), bg.y(), bg.z()));
  depth.create(height, width, CV_32F);
  depth.setTo(std::numeric_limits<float>::infinity());
}

void RasterizeMesh(const CameraIntrinsics& camera, const std::vector<Eigen::Vector3f>& p_cam,
                   const std::vector<Eigen::Vector3f>& n_cam, const std::vector<Eigen::Vector3f>& p_mesh,
                   const std::vector<Eigen::Vector3i>& triangles, const ShadeFn& shade, RasterBuffers* buffers) {
  const int w = camera.width_px, h = camera.height_px;
  std::vector<Eigen::Vector2f> px(p_cam.size());
  std::vector<char> ok(p_cam.size(), 0);
  for (size_t i = 0; i < p_cam.size(); ++i) {
    if (p_cam[i].z() < 1.f) continue;
    const auto q = camera.Project(p_cam[i].cast<double>());
    if (!q || !std::isfinite(q->x()) || !std::isfinite(q->y())) continue;
    px[i] = q->cast<float>();
    ok[i] = 1;
  }
  for (const Eigen::Vector3i& t : triangles) {
    const int a = t[0], b = t[1], c = t[2];
    if (!ok[a] || !ok[b] || !ok[c]) continue;
    const Eigen::Vector2f &A = px[a], &B = px[b], &C = px[c];
    const float area = (B.x() - A.x()) * (C.y() - A.y()) - (B.y() - A.y()) * (C.x() - A.x());
    if (std::abs(area) < 1e-8f) continue;
    const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({A.x(), B.x(), C.x()}))));
    const int x1 = std::min(w - 1, static_cast<int>(std::floor(std::max({A.x(), B.x(), C.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({A.y(), B.y(), C.y()}))));
    const int y1 = std::min(h - 1, static_cast<int>(std::floor(std::max({A.y(), B.y(), C.y()}))));
    if (x0 > x1 || y0 > y1) continue;
    const float inv_area = 1.f / area;
    const float iz[3] = {1.f / p_cam[a].z(), 1.f / p_cam[b].z(), 1.f / p_cam[c].z()};
    const float eps = -1e-5f;  // closes cracks along shared edges; the z-test resolves overlaps
    for (int y = y0; y <= y1; ++y) {
      float* depth_row = buffers->depth.ptr<float>(y);
      cv::Vec3f* colour_row = buffers->colour.ptr<cv::Vec3f>(y);
      for (int x = x0; x <= x1; ++x) {
        const float w0 = ((B.x() - x) * (C.y() - y) - (B.y() - y) * (C.x() - x)) * inv_area;
        const float w1 = ((C.x() - x) * (A.y() - y) - (C.y() - y) * (A.x() - x)) * inv_area;
        const float w2 = 1.f - w0 - w1;
        if (w0 < eps || w1 < eps || w2 < eps) continue;
        // Perspective-correct weights: screen weights divided by depth, renormalised.
        const float q0 = w0 * iz[0], q1 = w1 * iz[1], q2 = w2 * iz[2];
        const float sum = q0 + q1 + q2;
        const float z = 1.f / sum;
        if (!(z < depth_row[x])) continue;
        const float b0 = q0 * z, b1 = q1 * z, b2 = q2 * z;
        const Eigen::Vector3f point = b0 * p_cam[a] + b1 * p_cam[b] + b2 * p_cam[c];
        Eigen::Vector3f normal = b0 * n_cam[a] + b1 * n_cam[b] + b2 * n_cam[c];
        const float len = normal.norm();
        normal = len > 1e-12f ? Eigen::Vector3f(normal / len) : Eigen::Vector3f(0, 0, -1);
        if (normal.dot(point) > 0) normal = -normal;  // the back side faces the camera
        const Eigen::Vector3f mesh_point = b0 * p_mesh[a] + b1 * p_mesh[b] + b2 * p_mesh[c];
        const Eigen::Vector3f bgr = shade(point, normal, mesh_point);
        depth_row[x] = z;
        colour_row[x] = cv::Vec3f(bgr.x(), bgr.y(), bgr.z());
      }
    }
  }
}

}  // namespace facecap::capture_internal
