// The centre of a cut sticker from its uncut outline (cut_blob.h).
#include "facecap/tracking/cut_blob.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "facecap/core/error.h"

namespace facecap {

void CutBlobOptions::Check() const {
  if (!(min_side_strength >= 0 && min_side_strength <= 1)) throw Error("cut blob: min_side_strength must be in [0, 1]");
  if (!(min_occluder_fraction > 0)) throw Error("cut blob: min_occluder_fraction must be > 0");
  if (!(min_occluder_share >= 0 && min_occluder_share <= 1))
    throw Error("cut blob: min_occluder_share must be in [0, 1]");
  if (!(max_missing >= 0 && max_missing < 1)) throw Error("cut blob: max_missing must be in [0, 1)");
  if (!(min_contrast >= 0)) throw Error("cut blob: min_contrast must be >= 0");
}

namespace {
constexpr int kUpsample = 4;  // outline traced at a quarter pixel
}  // namespace

std::optional<CutBlobFit> FitCutBlob(const cv::Mat& bgr, const MarkerCandidate& blob, double expected_area_px,
                                     const CutBlobOptions& options) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw Error("cut blob: the image is empty or not 8-bit BGR");
  options.Check();
  if (blob.area_px < 8 || blob.box.width <= 0 || blob.box.height <= 0) return std::nullopt;
  const Eigen::Vector3f dir = blob.marker_bgr - blob.background_bgr;
  const float contrast2 = dir.squaredNorm();
  if (blob.marker_bgr.sum() <= 0 || contrast2 < options.min_contrast * options.min_contrast) return std::nullopt;
  const int margin = 3;
  const cv::Rect box =
      (cv::Rect(blob.box.x - margin, blob.box.y - margin, blob.box.width + 2 * margin, blob.box.height + 2 * margin)) &
      cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (box.width < 3 || box.height < 3 || box.width > 80 || box.height > 80) return std::nullopt;
  // Marker fraction of each pixel against the blob's local background (the detector's rim model).
  cv::Mat fraction(box.height, box.width, CV_32F);
  for (int y = 0; y < box.height; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(box.y + y) + box.x;
    float* out = fraction.ptr<float>(y);
    for (int x = 0; x < box.width; ++x) {
      const Eigen::Vector3f c(row[x][0], row[x][1], row[x][2]);
      out[x] = std::clamp((c - blob.background_bgr).dot(dir) / contrast2, 0.0f, 1.0f);
    }
  }
  cv::Mat fine, mask;
  cv::resize(fraction, fine, cv::Size(box.width * kUpsample, box.height * kUpsample), 0, 0, cv::INTER_LINEAR);
  cv::threshold(fine, mask, 0.5, 255, cv::THRESH_BINARY);
  mask.convertTo(mask, CV_8U);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  // The outline holding the blob's centroid (else the largest), in image pixels, every half pixel.
  auto to_image = [&](const cv::Point& p) {
    return Eigen::Vector2d(box.x + (p.x + 0.5) / kUpsample - 0.5, box.y + (p.y + 0.5) / kUpsample - 0.5);
  };
  const cv::Point2f centroid_fine((blob.centre_px.x() - box.x + 0.5) * kUpsample - 0.5,
                                  (blob.centre_px.y() - box.y + 0.5) * kUpsample - 0.5);
  int best = -1;
  double best_area = 0;
  for (size_t k = 0; k < contours.size(); ++k) {
    const double a = cv::contourArea(contours[k]);
    const bool holds = cv::pointPolygonTest(contours[k], centroid_fine, false) >= 0;
    if (holds) {
      best = static_cast<int>(k);
      break;
    }
    if (a > best_area) best_area = a, best = static_cast<int>(k);
  }
  if (best < 0) return std::nullopt;
  std::vector<Eigen::Vector2d> pts;
  for (size_t k = 0; k < contours[best].size(); k += kUpsample / 2) pts.push_back(to_image(contours[best][k]));
  const int n = static_cast<int>(pts.size());
  if (n < 12) return std::nullopt;
  CutBlobFit fit;
  // The side the occluder is on: where the colour just outside the outline is least like the
  // blob's background (the skin around an uncut sticker).
  {
    std::vector<double> w(n);
    std::vector<Eigen::Vector2d> u(n);
    double mean_w = 0;
    for (int k = 0; k < n; ++k) {
      u[k] = (pts[k] - blob.centre_px).normalized();
      const Eigen::Vector2d q = pts[k] + 1.5 * u[k];
      const int x = std::clamp(static_cast<int>(std::lround(q.x())), 0, bgr.cols - 1);
      const int y = std::clamp(static_cast<int>(std::lround(q.y())), 0, bgr.rows - 1);
      const cv::Vec3b c = bgr.at<cv::Vec3b>(y, x);
      w[k] = std::max(0.0f, -(Eigen::Vector3f(c[0], c[1], c[2]) - blob.background_bgr).dot(dir) / contrast2);
      mean_w += w[k] / n;
    }
    Eigen::Vector2d side = Eigen::Vector2d::Zero();
    for (int k = 0; k < n; ++k) side += (w[k] - mean_w) * u[k];
    double total = 0;
    int dark = 0;
    for (double x : w) total += x, dark += x >= options.min_occluder_fraction;
    fit.occluder_share = static_cast<double>(dark) / n;
    fit.side_strength = total > 1e-9 ? side.norm() / total : 0;
    if (fit.side_strength < options.min_side_strength || fit.occluder_share < options.min_occluder_share)
      return std::nullopt;
    fit.cut_normal = side.normalized();
  }
  fit.centre_px = blob.centre_px;
  if (expected_area_px > blob.area_px) {
    // A disc of the expected area, cut by a chord normal to cut_normal, leaving the blob's area:
    // the segment's central angle theta from (theta - sin theta) / 2 pi = missing fraction, its
    // centroid 4 r sin^3(theta/2) / (3 (theta - sin theta)) from the centre; the whole disc's
    // centroid is the visible part's moved towards the cut by missing / visible x that distance.
    const double missing = std::min(options.max_missing, 1 - blob.area_px / expected_area_px);
    double lo = 0, hi = M_PI;
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      ((mid - std::sin(mid)) / (2 * M_PI) < missing ? lo : hi) = mid;
    }
    const double theta = 0.5 * (lo + hi), r = std::sqrt(expected_area_px / M_PI);
    const double seg = theta - std::sin(theta);
    const double g = seg > 1e-9 ? 4 * r * std::pow(std::sin(theta / 2), 3) / (3 * seg) : r;
    const double shift = missing / (1 - missing) * g;
    if (shift > r) return std::nullopt;
    fit.centre_px = blob.centre_px + shift * fit.cut_normal;
  }
  return fit;
}

}  // namespace facecap
