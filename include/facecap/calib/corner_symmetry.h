// Sub-pixel chessboard corners by point symmetry: around an X-junction of two straight edges the
// image is symmetric under a half-turn about the corner, I(c + d) = I(c - d), whatever the edges'
// angles (perspective), the blur (any symmetric PSF) or the contrast. Minimising
// sum_d w(d) (I(c + d) - I(c - d))^2 over c (Gauss-Newton) removes the phase-dependent bias of
// gradient-orthogonality refiners (cv::cornerSubPix: ~0.055 px RMS on sharp 8-bit renders, against
// ~0.01 px here; docs/calib.md). Pixel centres are integer coordinates (OpenCV's convention).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace facecap::calib {

struct CornerSymmetryOptions {
  double presmooth_sigma_px = 1.2;  // Gaussian applied before sampling (bilinear interpolation noise)
  int radius_px = 7;                // half-size of the square window; keep below half the corner spacing
  int max_iterations = 10;
  double max_shift_px = 2.0;  // a refinement moving further than this from the guess fails
  void Check() const;         // throws facecap::Error naming the bad option
};

// Refines corners (pixels) of a CV_8UC1 image in place. Returns, per corner, whether it converged
// within max_shift_px; a failed corner keeps its input position. Throws facecap::Error for an
// empty or non-CV_8UC1 image.
std::vector<bool> RefineCornersBySymmetry(const cv::Mat& grey, std::vector<Eigen::Vector2d>* corners_px,
                                          const CornerSymmetryOptions& options = {});

}  // namespace facecap::calib
