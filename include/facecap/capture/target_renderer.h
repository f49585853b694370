// CPU renderer of a printed planar calibration target as a camera sees it: the synthetic views
// used by calibration tests and by the synthetic subject (capture). Exact pinhole geometry with the
// camera's OpenCV distortion; anti-aliased by s x s supersampling of each pixel's area.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "facecap/core/camera.h"
#include "facecap/core/planar_target.h"

namespace facecap::capture {

// How the target is lit, blurred and corrupted. Grey levels are in 0..255.
struct TargetRenderOptions {
  int supersample = 4;             // s x s samples per pixel (1..16)
  int edge_supersample = 16;       // pixels an edge crosses: resampled at this many per side (1..32;
                                   // <= supersample disables); see docs/capture.md, pixel convention
  double ink_level = 25.0;         // grey of the black ink
  double paper_level = 225.0;      // grey of the white paper
  double background_level = 90.0;  // grey outside the sheet (RenderTarget only)
  double blur_sigma_px = 0.0;      // Gaussian optical blur applied after sampling (0 = none)
  double noise_sigma = 0.0;        // additive Gaussian sensor noise (grey levels, 0 = none)
  uint64_t noise_seed = 1;         // the same seed gives the same noise
  bool colour = false;             // CV_8UC3 (BGR, grey) instead of CV_8UC1 (RenderTarget only)
  // Throws facecap::Error naming the first out-of-range option.
  void Check() const;
};

// Renders `target` seen through `camera` (its width_px x height_px, distortion included) with the
// target at camera_from_target (target frame: plane z = 0, mm). Returns CV_8UC1 (or CV_8UC3 when
// options.colour). Pixel (u, v) integer coordinates are pixel centres (OpenCV's convention).
// Throws facecap::Error for invalid intrinsics or options.
cv::Mat RenderTarget(const PlanarTarget& target, const CameraIntrinsics& camera, const Rigid3d& camera_from_target,
                     const TargetRenderOptions& options = {});

// Composites the target over an existing image (CV_8UC1 or CV_8UC3 of the camera's size): pixels
// the sheet covers partly are blended by coverage. Blur and noise, when set, then apply to the whole
// image (they are properties of the lens and sensor). Throws facecap::Error on a size/type mismatch.
void RenderTargetInto(const PlanarTarget& target, const CameraIntrinsics& camera, const Rigid3d& camera_from_target,
                      cv::Mat& image, const TargetRenderOptions& options = {});

}  // namespace facecap::capture
