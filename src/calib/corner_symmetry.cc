#include "facecap/calib/corner_symmetry.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

// Bilinear sample with the value and its derivatives in x and y (clamped at the border).
double Sample(const cv::Mat1f& im, double x, double y, double* dx, double* dy) {
  int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  x0 = std::clamp(x0, 0, im.cols - 2);
  y0 = std::clamp(y0, 0, im.rows - 2);
  const double a = x - x0, b = y - y0;
  const float *r0 = im.ptr<float>(y0), *r1 = im.ptr<float>(y0 + 1);
  const double i00 = r0[x0], i10 = r0[x0 + 1], i01 = r1[x0], i11 = r1[x0 + 1];
  *dx = (1 - b) * (i10 - i00) + b * (i11 - i01);
  *dy = (1 - a) * (i01 - i00) + a * (i11 - i10);
  return (1 - b) * ((1 - a) * i00 + a * i10) + b * ((1 - a) * i01 + a * i11);
}

std::optional<Eigen::Vector2d> RefineOne(const cv::Mat1f& im, const Eigen::Vector2d& guess,
                                         const CornerSymmetryOptions& o) {
  const int R = o.radius_px;
  const double sigma_w = 0.6 * R;  // Gaussian window weight
  Eigen::Vector2d c = guess;
  for (int it = 0; it < o.max_iterations; ++it) {
    if (c.x() - R < 0 || c.y() - R < 0 || c.x() + R > im.cols - 1 || c.y() + R > im.rows - 1) return std::nullopt;
    Eigen::Matrix2d JtJ = Eigen::Matrix2d::Zero();
    Eigen::Vector2d Jtr = Eigen::Vector2d::Zero();
    // Half of the window: each pair (d, -d) once.
    for (int j = -R; j <= R; ++j)
      for (int i = 0; i <= R; ++i) {
        if (i == 0 && j <= 0) continue;
        const double w = std::exp(-(i * i + j * j) / (2 * sigma_w * sigma_w));
        double pdx, pdy, mdx, mdy;
        const double r = Sample(im, c.x() + i, c.y() + j, &pdx, &pdy) - Sample(im, c.x() - i, c.y() - j, &mdx, &mdy);
        const Eigen::Vector2d J(pdx - mdx, pdy - mdy);  // d r / d c
        JtJ += w * J * J.transpose();
        Jtr += w * J * r;
      }
    if (!(JtJ.determinant() > 1e-12 * JtJ.squaredNorm())) return std::nullopt;  // flat window
    const Eigen::Vector2d step = -JtJ.ldlt().solve(Jtr);
    c += step;
    if (!((c - guess).norm() <= o.max_shift_px)) return std::nullopt;
    if (step.norm() < 1e-4) break;
  }
  return c;
}

}  // namespace

void CornerSymmetryOptions::Check() const {
  if (!(presmooth_sigma_px >= 0 && presmooth_sigma_px <= 10))
    throw Error("CornerSymmetryOptions: presmooth_sigma_px must be in [0, 10]");
  if (radius_px < 2 || radius_px > 50) throw Error("CornerSymmetryOptions: radius_px must be 2..50");
  if (max_iterations < 1) throw Error("CornerSymmetryOptions: max_iterations must be >= 1");
  if (!(max_shift_px > 0)) throw Error("CornerSymmetryOptions: max_shift_px must be > 0");
}

std::vector<bool> RefineCornersBySymmetry(const cv::Mat& grey, std::vector<Eigen::Vector2d>* corners_px,
                                          const CornerSymmetryOptions& options) {
  options.Check();
  if (grey.empty() || grey.type() != CV_8UC1) throw Error("RefineCornersBySymmetry: image must be a non-empty CV_8UC1");
  if (corners_px == nullptr) throw Error("RefineCornersBySymmetry: corners_px is null");
  cv::Mat1f im;
  grey.convertTo(im, CV_32F);
  if (options.presmooth_sigma_px > 0)
    cv::GaussianBlur(im, im, cv::Size(0, 0), options.presmooth_sigma_px, options.presmooth_sigma_px,
                     cv::BORDER_REPLICATE);
  std::vector<bool> ok(corners_px->size(), false);
  for (size_t k = 0; k < corners_px->size(); ++k)
    if (const auto c = RefineOne(im, (*corners_px)[k], options)) {
      (*corners_px)[k] = *c;
      ok[k] = true;
    }
  return ok;
}

}  // namespace facecap::calib
