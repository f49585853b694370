#include "facecap/calib/view_collector.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "facecap/core/error.h"

namespace facecap::calib {

void ViewCollectorOptions::Check() const {
  if (!(min_sharpness >= 0)) throw Error("ViewCollectorOptions: min_sharpness must be >= 0");
  if (!(min_pose_change >= 0 && min_pose_change < 1))
    throw Error("ViewCollectorOptions: min_pose_change must be in [0, 1)");
  if (coverage_cols < 1 || coverage_rows < 1 || coverage_cols > 100 || coverage_rows > 100)
    throw Error("ViewCollectorOptions: coverage grid must be 1..100 cells each way");
}

double TargetSharpness(const cv::Mat& image, const TargetDetection& det) {
  if (!det.found || det.image_points_px.empty() || image.empty()) return 0;
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (const auto& p : det.image_points_px)
    u0 = std::min(u0, p.x()), v0 = std::min(v0, p.y()), u1 = std::max(u1, p.x()), v1 = std::max(v1, p.y());
  const cv::Rect box = cv::Rect(cv::Point(static_cast<int>(u0) - 10, static_cast<int>(v0) - 10),
                                cv::Point(static_cast<int>(u1) + 11, static_cast<int>(v1) + 11)) &
                       cv::Rect(0, 0, grey.cols, grey.rows);
  if (box.width < 5 || box.height < 5) return 0;
  cv::Mat roi, gx, gy, mag;
  grey(box).convertTo(roi, CV_32F);
  cv::Sobel(roi, gx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(roi, gy, CV_32F, 0, 1, 3, 1.0 / 8);
  cv::magnitude(gx, gy, mag);
  auto percentile = [](const cv::Mat& m, double q) {
    std::vector<float> v(m.begin<float>(), m.end<float>());
    const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * v.size()));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return static_cast<double>(v[k]);
  };
  const double range = percentile(roi, 0.95) - percentile(roi, 0.05);
  if (range < 5) return 0;
  return percentile(mag, 0.98) / range;
}

ViewCollector::ViewCollector(PlanarTarget target, cv::Size size, ViewCollectorOptions options)
    : target_(std::move(target)), size_(size), options_(options) {
  options_.Check();
  if (size.width <= 0 || size.height <= 0) throw Error("ViewCollector: image size must be positive");
  Recount();
}

ViewVerdict ViewCollector::Evaluate(const cv::Mat& left, const cv::Mat& right, const TargetDetection& dl,
                                    const TargetDetection& dr) const {
  ViewVerdict v;
  v.pose_change = 1;
  if (!dl.found) return v.reason = "left: " + (dl.reason.empty() ? "target not found" : dl.reason), v;
  if (!dr.found) return v.reason = "right: " + (dr.reason.empty() ? "target not found" : dr.reason), v;
  if (left.size() != size_ || right.size() != size_) return v.reason = "image size differs from the collector's", v;
  v.sharpness = std::min(TargetSharpness(left, dl), TargetSharpness(right, dr));
  if (v.sharpness < options_.min_sharpness) {
    std::ostringstream m;
    m.precision(2);
    m << "blurry (sharpness " << v.sharpness << " < " << options_.min_sharpness << ")";
    return v.reason = m.str(), v;
  }
  const double diag = std::hypot(size_.width, size_.height);
  for (size_t k = 0; k < views_.size(); ++k) {
    const auto& kept = views_[k].left.image_points_px;
    double sum = 0;
    for (size_t i = 0; i < kept.size() && i < dl.image_points_px.size(); ++i)
      sum += (kept[i] - dl.image_points_px[i]).norm();
    const double change = sum / std::max<size_t>(1, kept.size()) / diag;
    if (change < v.pose_change) v.pose_change = change;
    if (change < options_.min_pose_change) return v.reason = "same pose as view " + std::to_string(k), v;
  }
  v.accepted = true;
  return v;
}

ViewVerdict ViewCollector::Offer(const cv::Mat& left, const cv::Mat& right, const TargetDetection& dl,
                                 const TargetDetection& dr, const std::string& name) {
  ViewVerdict v = Evaluate(left, right, dl, dr);
  if (v.accepted) {
    views_.push_back({name.empty() ? "view " + std::to_string(views_.size()) : name, dl, dr});
    Recount();
  }
  return v;
}

void ViewCollector::Remove(size_t i) {
  if (i >= views_.size()) throw Error("ViewCollector: no view " + std::to_string(i));
  views_.erase(views_.begin() + static_cast<long>(i));
  Recount();
}

void ViewCollector::Recount() {
  left_coverage_ = cv::Mat::zeros(options_.coverage_rows, options_.coverage_cols, CV_32S);
  right_coverage_ = cv::Mat::zeros(options_.coverage_rows, options_.coverage_cols, CV_32S);
  auto add = [&](cv::Mat& map, const std::vector<Eigen::Vector2d>& pts) {
    for (const auto& p : pts) {
      const int c = std::clamp(static_cast<int>(p.x() / size_.width * map.cols), 0, map.cols - 1);
      const int r = std::clamp(static_cast<int>(p.y() / size_.height * map.rows), 0, map.rows - 1);
      ++map.at<int>(r, c);
    }
  };
  for (const auto& v : views_)
    add(left_coverage_, v.left.image_points_px), add(right_coverage_, v.right.image_points_px);
}

double ViewCollector::CoverageFraction() const {
  return (cv::countNonZero(left_coverage_) + cv::countNonZero(right_coverage_)) / (2.0 * left_coverage_.total());
}

}  // namespace facecap::calib
