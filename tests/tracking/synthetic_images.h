// Test helpers: skin-coloured noisy images with anti-aliased coloured discs at known sub-pixel
// centres (pixel (x, y) centred at integer (x, y)), and a known stereo rig to project through.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "facecap/core/camera.h"

namespace facecap::testing {

struct Disc {
  Eigen::Vector2d centre_px;
  double radius_px;
  cv::Vec3b bgr;
  double width_scale = 1;  // x semi-axis = width_scale * radius_px: a disc foreshortened (cos of its tilt)
};

// Skin background (BGR ~ (120,150,205)) with a horizontal shading ramp and Gaussian noise.
inline cv::Mat SkinBackground(int width, int height, double noise_sigma, uint32_t seed) {
  cv::Mat img(height, width, CV_8UC3);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, noise_sigma);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double shade = 0.85 + 0.25 * x / width;
      cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      p[0] = cv::saturate_cast<uint8_t>(120 * shade + noise(rng));
      p[1] = cv::saturate_cast<uint8_t>(150 * shade + noise(rng));
      p[2] = cv::saturate_cast<uint8_t>(205 * shade + noise(rng));
    }
  return img;
}

// Draws a disc (an ellipse when width_scale < 1) with 8x8 supersampled coverage blended over the existing pixels.
// The image blurred (Gaussian, blur_sigma px) with Gaussian noise of sigma `noise` (seeded) added.
inline cv::Mat BlurredNoisy(cv::Mat img, double blur_sigma, double noise, uint32_t seed) {
  cv::GaussianBlur(img, img, cv::Size(0, 0), blur_sigma);
  cv::Mat n(img.size(), CV_32FC3);
  cv::RNG rng(seed);
  rng.fill(n, cv::RNG::NORMAL, 0.0, noise);
  cv::Mat f;
  img.convertTo(f, CV_32FC3);
  f += n;
  f.convertTo(img, CV_8UC3);
  return img;
}

inline void DrawDisc(cv::Mat* img, const Disc& d) {
  const int x0 = std::max(0, static_cast<int>(std::floor(d.centre_px.x() - d.radius_px - 1)));
  const int x1 = std::min(img->cols - 1, static_cast<int>(std::ceil(d.centre_px.x() + d.radius_px + 1)));
  const int y0 = std::max(0, static_cast<int>(std::floor(d.centre_px.y() - d.radius_px - 1)));
  const int y1 = std::min(img->rows - 1, static_cast<int>(std::ceil(d.centre_px.y() + d.radius_px + 1)));
  const int ss = 8;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      int inside = 0;
      for (int sy = 0; sy < ss; ++sy)
        for (int sx = 0; sx < ss; ++sx) {
          const double px = x - 0.5 + (sx + 0.5) / ss, py = y - 0.5 + (sy + 0.5) / ss;
          inside += std::hypot((px - d.centre_px.x()) / d.width_scale, py - d.centre_px.y()) <= d.radius_px;
        }
      if (!inside) continue;
      const double a = static_cast<double>(inside) / (ss * ss);
      cv::Vec3b& p = img->at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uint8_t>((1 - a) * p[c] + a * d.bgr[c]);
    }
}

// A 640x480 rig: f = 800 px, 120 mm baseline along +x, verged 4 degrees inwards, mild distortion.
inline StereoRig TestRig(bool distortion = true) {
  StereoRig rig;
  for (CameraIntrinsics* c : {&rig.left, &rig.right}) {
    c->width_px = 640;
    c->height_px = 480;
    c->fx_px = 800;
    c->fy_px = 800;
    c->cx_px = 320;
    c->cy_px = 240;
    if (distortion) c->dist = {-0.08, 0.02, 0.0005, -0.0003, 0.0};
  }
  rig.right.cx_px = 318;
  rig.right.fx_px = 805;
  rig.right.fy_px = 805;
  // right camera at +120 mm x, turned 8 degrees about y towards the subject at ~650 mm.
  const double angle = 8.0 * M_PI / 180;
  rig.right_from_left.R = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rig.right_from_left.t_mm = -(rig.right_from_left.R * Eigen::Vector3d(120, 0, 0));
  return rig;
}

}  // namespace facecap::testing
