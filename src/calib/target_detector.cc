#include "facecap/calib/target_detector.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "facecap/calib/corner_symmetry.h"
#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

double MeanGrey(const cv::Mat& grey, const Eigen::Vector2d& p, int r) {
  const int u = static_cast<int>(std::lround(p.x())), v = static_cast<int>(std::lround(p.y()));
  const cv::Rect box = cv::Rect(u - r, v - r, 2 * r + 1, 2 * r + 1) & cv::Rect(0, 0, grey.cols, grey.rows);
  if (box.area() == 0) return -1;
  return cv::mean(grey(box))[0];
}

// Reorders OpenCV's chessboard corners into PlanarTarget order: right-handed grid, and corner 0 the
// one whose outer diagonal square is black (unique when cols + rows is odd).
std::vector<Eigen::Vector2d> CanonicalChessboard(const cv::Mat& grey, const std::vector<Eigen::Vector2d>& in, int cols,
                                                 int rows) {
  auto at = [&](const std::vector<Eigen::Vector2d>& p, int c, int r) { return p[r * cols + c]; };
  std::vector<Eigen::Vector2d> p = in;
  if (Cross(at(p, 1, 0) - at(p, 0, 0), at(p, 0, 1) - at(p, 0, 0)) < 0) {  // mirrored: flip rows
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) p[r * cols + c] = in[(rows - 1 - r) * cols + c];
  }
  auto outer_darkness = [&](const std::vector<Eigen::Vector2d>& q) {
    const Eigen::Vector2d c0 = at(q, 0, 0), c11 = at(q, 1, 1);
    const Eigen::Vector2d probe = c0 + 0.5 * (c0 - c11);
    const int r = std::max(1, static_cast<int>(0.15 * (c11 - c0).norm()));
    return MeanGrey(grey, probe, r);
  };
  std::vector<Eigen::Vector2d> rotated(p.rbegin(), p.rend());  // 180 degrees
  const double here = outer_darkness(p), there = outer_darkness(rotated);
  const bool ambiguous = (cols + rows) % 2 == 0;
  if (!ambiguous && here >= 0 && there >= 0) return here <= there ? p : rotated;
  // Ambiguous board: corner 0 nearest the image's top-left.
  return p.front().sum() <= rotated.front().sum() ? p : rotated;
}

TargetDetection DetectChessboard(const cv::Mat& grey, const PlanarTarget& t, const DetectionOptions& o) {
  TargetDetection det;
  std::vector<cv::Point2f> corners;
  int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
  if (o.fast) flags |= cv::CALIB_CB_FAST_CHECK;
  const bool found = cv::findChessboardCorners(grey, cv::Size(t.cols, t.rows), corners, flags);
  det.features_seen = static_cast<int>(corners.size());
  if (!found) {
    det.reason = "chessboard " + std::to_string(t.cols) + "x" + std::to_string(t.rows) + " not (fully) found";
    return det;
  }
  // Sub-pixel window: about a third of the smallest corner spacing, 2..11 px.
  double spacing = 1e9;
  for (int r = 0; r < t.rows; ++r)
    for (int c = 0; c + 1 < t.cols; ++c)
      spacing = std::min<double>(spacing, cv::norm(corners[r * t.cols + c + 1] - corners[r * t.cols + c]));
  if (!o.fast) {
    const int win = std::clamp(static_cast<int>(spacing / 3), 2, 11);
    cv::cornerSubPix(grey, corners, cv::Size(win, win), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
  }
  std::vector<Eigen::Vector2d> pts;
  for (const auto& c : corners) {
    if (c.x < o.border_margin_px || c.y < o.border_margin_px || c.x > grey.cols - 1 - o.border_margin_px ||
        c.y > grey.rows - 1 - o.border_margin_px) {
      det.reason = "target not fully seen: a corner touches the image border";
      return det;
    }
    pts.emplace_back(c.x, c.y);
  }
  if (!o.fast) {
    // cornerSubPix's gradient test leaves a ~0.05 px phase-dependent bias; the half-turn symmetry
    // of the X-junction removes it (corner_symmetry.h). The window stays inside the squares.
    CornerSymmetryOptions so;
    so.radius_px = std::clamp(static_cast<int>(0.3 * spacing), 2, 7);
    std::vector<Eigen::Vector2d> refined = pts;
    const std::vector<bool> ok = RefineCornersBySymmetry(grey, &refined, so);
    if (std::all_of(ok.begin(), ok.end(), [](bool b) { return b; })) pts = refined;
  }
  det.image_points_px = CanonicalChessboard(grey, pts, t.cols, t.rows);
  det.found = true;
  return det;
}

TargetDetection DetectAsymmetricCircles(const cv::Mat& grey, const PlanarTarget& t, const DetectionOptions& o) {
  TargetDetection det;
  cv::SimpleBlobDetector::Params params;
  params.minArea = 8;
  params.maxArea = static_cast<float>(0.05 * grey.total());
  params.minDistBetweenBlobs = 3;
  const cv::Ptr<cv::FeatureDetector> blobs = cv::SimpleBlobDetector::create(params);
  std::vector<cv::Point2f> centres;
  const bool found = cv::findCirclesGrid(grey, cv::Size(t.cols, t.rows), centres, cv::CALIB_CB_ASYMMETRIC_GRID, blobs);
  det.features_seen = static_cast<int>(centres.size());
  if (!found) {
    det.reason =
        "asymmetric circle grid " + std::to_string(t.cols) + "x" + std::to_string(t.rows) + " not (fully) found";
    return det;
  }
  double spacing = 1e9;
  for (size_t i = 0; i + 1 < centres.size(); ++i)
    spacing = std::min<double>(spacing, cv::norm(centres[i + 1] - centres[i]));
  // Spacing within a row is 2 pitches; the circle radius is 0.3 pitch.
  const double radius = 1.5 * 0.3 * spacing / 2 + 2;
  for (const auto& c : centres) {
    Eigen::Vector2d p(c.x, c.y);
    if (!o.fast && !RefineDarkBlobCentre(grey, p, radius, &p)) {
      det.reason = "target not fully seen: a circle touches the image border";
      return det;
    }
    det.image_points_px.push_back(p);
  }
  det.found = true;
  return det;
}

}  // namespace

void DetectionOptions::Check() const {
  if (!(border_margin_px >= 0 && border_margin_px < 100))
    throw Error("DetectionOptions: border_margin_px must be in [0, 100)");
}

constexpr int kMinDetectionSidePx = 16;
constexpr int kQuickCheckSidePx = 1024;

TargetDetection DetectTarget(const cv::Mat& image, const PlanarTarget& target, const DetectionOptions& options) {
  options.Check();
  if (image.empty()) throw Error("DetectTarget: empty image");
  cv::Mat grey;
  if (image.type() == CV_8UC1)
    grey = image;
  else if (image.type() == CV_8UC3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    throw Error("DetectTarget: image must be CV_8UC1 or CV_8UC3");
  if (target.points_mm.empty()) throw Error("DetectTarget: target has no points");
  if (image.cols < kMinDetectionSidePx || image.rows < kMinDetectionSidePx)
    throw Error("DetectTarget: the image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                " px; the target detector needs at least " + std::to_string(kMinDetectionSidePx) + " px a side");
  // A large image without a target makes the detectors search for tens of seconds (8000x8000:
  // 25 s); the same detector at about 1024 px refuses it in milliseconds. A target that fills too
  // little of such an image to be found there would not calibrate well anyway.
  const int long_side = std::max(grey.cols, grey.rows);
  if (long_side > 2 * kQuickCheckSidePx) {
    const double scale = static_cast<double>(kQuickCheckSidePx) / long_side;
    cv::Mat small;
    cv::resize(grey, small, cv::Size(), scale, scale, cv::INTER_AREA);
    DetectionOptions quick = options;
    quick.fast = true;
    quick.border_margin_px = options.border_margin_px * scale;
    TargetDetection reduced = DetectTarget(small, target, quick);
    if (!reduced.found) {
      reduced.reason += " (quick check at " + std::to_string(small.cols) + "x" + std::to_string(small.rows) + ")";
      return reduced;
    }
  }
  switch (target.kind) {
    case TargetKind::kChessboard: return DetectChessboard(grey, target, options);
    case TargetKind::kAsymmetricCircles: return DetectAsymmetricCircles(grey, target, options);
    case TargetKind::kCircles30: return DetectCircles30(grey, target, options);
  }
  throw Error("DetectTarget: unknown target kind");
}

}  // namespace facecap::calib
