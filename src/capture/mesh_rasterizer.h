// Internal: a z-buffered triangle rasterizer on the CPU for the synthetic subject. Triangles are
// drawn between their projected (distorted) vertices with perspective-correct interpolation of
// depth, normal and the mesh-frame position (for procedural skin texture). Pixel centres are at
// integer coordinates (OpenCV's convention).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <opencv2/core.hpp>
#include <vector>

#include "facecap/core/camera.h"

namespace facecap::capture_internal {

struct RasterBuffers {
  cv::Mat colour;  // CV_32FC3 BGR, 0..255
  cv::Mat depth;   // CV_32F, camera z in mm; +inf where nothing was drawn
  void Reset(int width, int height, const Eigen::Vector3d& background_bgr);
};

// Shades a surface point: camera-frame position, unit normal facing the camera, and the
// mesh-frame position (texture coordinate). Returns BGR 0..255.
using ShadeFn =
    std::function<Eigen::Vector3f(const Eigen::Vector3f& point_in_cam_mm, const Eigen::Vector3f& normal_in_cam,
                                  const Eigen::Vector3f& point_in_mesh_mm)>;

// Draws the triangles (both sides). Vertices closer than 1 mm to the camera plane drop their
// triangles.
void RasterizeMesh(const CameraIntrinsics& camera, const std::vector<Eigen::Vector3f>& points_in_cam_mm,
                   const std::vector<Eigen::Vector3f>& normals_in_cam,
                   const std::vector<Eigen::Vector3f>& points_in_mesh_mm, const std::vector<Eigen::Vector3i>& triangles,
                   const ShadeFn& shade, RasterBuffers* buffers);

}  // namespace facecap::capture_internal
