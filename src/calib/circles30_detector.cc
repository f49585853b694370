// The 30-circle target detector (layout: assets/targets/circles30.json, docs/calib.md).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "facecap/calib/target_detector.h"
#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

struct Blob {
  Eigen::Vector2d centre;
  double area = 0;      // grey-weighted area, px^2
  double major_px = 0;  // ellipse semi-axes from cv::fitEllipse
  double minor_px = 0;
  bool touches_border = false;
};

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Homography grid (col, row) -> image by DLT (Hartley & Zisserman 2003, alg. 4.2, normalised).
bool FitHomography(const std::vector<Eigen::Vector2d>& from, const std::vector<Eigen::Vector2d>& to,
                   Eigen::Matrix3d* H) {
  const int n = static_cast<int>(from.size());
  if (n < 4) return false;
  auto normaliser = [](const std::vector<Eigen::Vector2d>& p) {
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    for (const auto& q : p) m += q;
    m /= p.size();
    double d = 0;
    for (const auto& q : p) d += (q - m).norm();
    d = std::max(d / p.size(), 1e-12);
    const double s = std::sqrt(2.0) / d;
    Eigen::Matrix3d T;
    T << s, 0, -s * m.x(), 0, s, -s * m.y(), 0, 0, 1;
    return T;
  };
  const Eigen::Matrix3d Tf = normaliser(from), Tt = normaliser(to);
  Eigen::MatrixXd A(2 * n, 9);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d x = Tf * from[i].homogeneous();
    const Eigen::Vector3d y = Tt * to[i].homogeneous();
    A.row(2 * i) << 0, 0, 0, -x.transpose(), y.y() * x.transpose();
    A.row(2 * i + 1) << x.transpose(), 0, 0, 0, -y.x() * x.transpose();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d Hn;
  Hn << h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8];
  *H = Tt.inverse() * Hn * Tf;
  return std::isfinite(H->norm());
}

std::vector<Blob> FindDarkBlobs(const cv::Mat& grey, const DetectionOptions& options) {
  // Local threshold: dark blobs on white paper, whatever the lighting gradient.
  int block = std::max(15, std::min(grey.cols, grey.rows) / 6) | 1;
  cv::Mat bin;
  cv::adaptiveThreshold(grey, bin, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV, block, 15);
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(bin, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  std::vector<Blob> blobs;
  for (size_t i = 0; i < contours.size(); ++i) {
    if (hierarchy[i][3] >= 0) continue;  // a hole
    const auto& c = contours[i];
    if (c.size() < 8) continue;
    const double area = cv::contourArea(c);
    if (area < 10 || area > 0.05 * grey.total()) continue;
    const cv::RotatedRect e = cv::fitEllipse(c);
    const double a = 0.5 * std::max(e.size.width, e.size.height), b = 0.5 * std::min(e.size.width, e.size.height);
    if (!(b > 1.0) || a / b > 6) continue;
    // Elliptic: the contour area matches the fitted ellipse, and the contour is convex.
    if (std::abs(area / (M_PI * a * b) - 1) > 0.2) continue;
    std::vector<cv::Point> hull;
    cv::convexHull(c, hull);
    if (area / std::max(1.0, cv::contourArea(hull)) < 0.9) continue;
    // Holes inside (a ring or a chessboard corner) are not circles.
    if (hierarchy[i][2] >= 0 && cv::contourArea(contours[hierarchy[i][2]]) > 0.05 * area) continue;
    Blob blob;
    blob.major_px = a, blob.minor_px = b;
    const cv::Rect box = cv::boundingRect(c);
    const int m = static_cast<int>(std::ceil(options.border_margin_px));
    blob.touches_border =
        box.x <= m || box.y <= m || box.x + box.width >= grey.cols - m || box.y + box.height >= grey.rows - m;
    Eigen::Vector2d refined(e.center.x, e.center.y);
    double weighted_area = area;
    if (!options.fast && !blob.touches_border)
      RefineDarkBlobCentre(grey, refined, 1.5 * a + 2, &refined, &weighted_area);
    blob.centre = refined;
    blob.area = weighted_area;
    blobs.push_back(blob);
  }
  return blobs;
}

}  // namespace

bool RefineDarkBlobCentre(const cv::Mat& grey, const Eigen::Vector2d& guess, double radius, Eigen::Vector2d* centre,
                          double* area_out) {
  Eigen::Vector2d c = guess;
  double area = 0;
  const double ring = 1.5;
  for (int iter = 0; iter < 4; ++iter) {
    const int u0 = static_cast<int>(std::floor(c.x() - radius - ring)),
              u1 = static_cast<int>(std::ceil(c.x() + radius + ring));
    const int v0 = static_cast<int>(std::floor(c.y() - radius - ring)),
              v1 = static_cast<int>(std::ceil(c.y() + radius + ring));
    if (u0 < 0 || v0 < 0 || u1 >= grey.cols || v1 >= grey.rows) return false;
    // Paper level: mean of the annulus [radius, radius + ring]; ink: the darkest pixel inside.
    double paper_sum = 0, ink = 255;
    int paper_n = 0;
    for (int v = v0; v <= v1; ++v) {
      const uchar* row = grey.ptr<uchar>(v);
      for (int u = u0; u <= u1; ++u) {
        const double d = std::hypot(u - c.x(), v - c.y());
        if (d >= radius && d <= radius + ring)
          paper_sum += row[u], ++paper_n;
        else if (d < radius)
          ink = std::min(ink, static_cast<double>(row[u]));
      }
    }
    if (paper_n == 0) return false;
    const double paper = paper_sum / paper_n;
    if (paper - ink < 10) return false;
    double sw = 0, su = 0, sv = 0;
    for (int v = v0; v <= v1; ++v) {
      const uchar* row = grey.ptr<uchar>(v);
      for (int u = u0; u <= u1; ++u) {
        if (std::hypot(u - c.x(), v - c.y()) >= radius) continue;
        const double w = std::clamp((paper - row[u]) / (paper - ink), 0.0, 1.0);
        sw += w, su += w * u, sv += w * v;
      }
    }
    if (sw <= 0) return false;
    const Eigen::Vector2d next(su / sw, sv / sw);
    area = sw;
    const double moved = (next - c).norm();
    c = next;
    if (moved < 1e-3) break;
  }
  *centre = c;
  if (area_out) *area_out = area;
  return true;
}

TargetDetection DetectCircles30(const cv::Mat& grey, const PlanarTarget& target, const DetectionOptions& options) {
  if (target.kind != TargetKind::kCircles30 || target.points_mm.size() != 30 || target.radii_mm.size() != 30)
    throw Error("DetectCircles30: target is not a circles30 layout");
  if (grey.empty() || grey.type() != CV_8UC1) throw Error("DetectCircles30: need a non-empty CV_8UC1 image");
  TargetDetection det;
  std::vector<Blob> blobs = FindDarkBlobs(grey, options);
  det.features_seen = static_cast<int>(blobs.size());
  if (blobs.size() < 3) {
    det.reason = "target not found (" + std::to_string(blobs.size()) + " circles seen)";
    return det;
  }
  const int n = static_cast<int>(blobs.size());
  // Marks: blobs clearly larger than the smallest of their 4 nearest neighbours (local comparison,
  // so perspective shrinking across the target does not matter).
  const double mark_ratio = std::pow(target.radii_mm[0] / target.circle_radius_mm, 2);
  const double threshold = 0.5 * (1 + mark_ratio);
  std::vector<int> marks;
  std::vector<std::vector<int>> neighbours(n);
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> d;
    for (int j = 0; j < n; ++j)
      if (j != i) d.emplace_back((blobs[i].centre - blobs[j].centre).norm(), j);
    std::sort(d.begin(), d.end());
    double min_area = 1e300;
    for (size_t k = 0; k < std::min<size_t>(4, d.size()); ++k) {
      neighbours[i].push_back(d[k].second);
      min_area = std::min(min_area, blobs[d[k].second].area);
    }
    if (blobs[i].area > threshold * min_area) marks.push_back(i);
  }
  // The L: a corner mark whose two arms go to the other marks, about equally long and at an angle.
  int best_c = -1, best_a = -1, best_b = -1;
  double best_score = 1e300;
  for (int c : marks)
    for (int a : marks)
      for (int b : marks) {
        if (a == c || b == c || a >= b) continue;
        const Eigen::Vector2d da = blobs[a].centre - blobs[c].centre, db = blobs[b].centre - blobs[c].centre;
        const double la = da.norm(), lb = db.norm();
        const double ratio = std::max(la, lb) / std::min(la, lb);
        const double cosang = std::abs(da.dot(db)) / (la * lb);
        if (ratio > 2.0 || cosang > 0.8) continue;
        const double score = (ratio - 1) + cosang;
        if (score < best_score) best_score = score, best_c = c, best_a = a, best_b = b;
      }
  if (best_c < 0) {
    det.reason = "the three large orientation circles were not found (" + std::to_string(marks.size()) +
                 " candidates, " + std::to_string(blobs.size()) + " circles seen)";
    return det;
  }
  // Handedness (the printed side faces the camera): (1,0) x (0,1) > 0 in image coordinates.
  if (Cross(blobs[best_a].centre - blobs[best_c].centre, blobs[best_b].centre - blobs[best_c].centre) < 0)
    std::swap(best_a, best_b);
  const int cols = target.cols, rows = target.rows;
  std::vector<int> assigned(cols * rows, -1);
  std::vector<bool> used(n, false);
  assigned[0] = best_c, assigned[1] = best_a, assigned[cols] = best_b;
  used[best_c] = used[best_a] = used[best_b] = true;
  // Grow the grid: predict unassigned nodes next to assigned ones from the current fit (affine from
  // the three marks, then a homography), accept the nearest unused blob within 30% of the local
  // grid step.
  for (int round = 0; round < 2 * (cols + rows); ++round) {
    std::vector<Eigen::Vector2d> from, to;
    for (int k = 0; k < cols * rows; ++k)
      if (assigned[k] >= 0) from.emplace_back(k % cols, k / cols), to.push_back(blobs[assigned[k]].centre);
    Eigen::Matrix3d H;
    if (from.size() < 5 || !FitHomography(from, to, &H)) {
      const Eigen::Vector2d o = blobs[assigned[0]].centre;
      H << blobs[assigned[1]].centre - o, blobs[assigned[cols]].centre - o, o, 0, 0, 1;
    }
    auto predict = [&](double i, double j) {
      const Eigen::Vector3d p = H * Eigen::Vector3d(i, j, 1);
      return Eigen::Vector2d(p.head<2>() / p.z());
    };
    bool progress = false;
    const std::vector<int> known = assigned;  // grow one ring per round, from this round's fit
    for (int k = 0; k < cols * rows; ++k) {
      if (assigned[k] >= 0) continue;
      const int i = k % cols, j = k / cols;
      const bool next_to = (i > 0 && known[k - 1] >= 0) || (i + 1 < cols && known[k + 1] >= 0) ||
                           (j > 0 && known[k - cols] >= 0) || (j + 1 < rows && known[k + cols] >= 0);
      if (!next_to) continue;
      const Eigen::Vector2d p = predict(i, j);
      const double step = std::min((predict(i + 0.5, j) - predict(i - 0.5, j)).norm(),
                                   (predict(i, j + 0.5) - predict(i, j - 0.5)).norm());
      int best = -1;
      double best_d = 0.3 * step;
      for (int b = 0; b < n; ++b) {
        if (used[b]) continue;
        const double d = (blobs[b].centre - p).norm();
        if (d < best_d) best_d = d, best = b;
      }
      if (best >= 0) {
        assigned[k] = best;
        used[best] = true;
        progress = true;
      }
    }
    if (!progress) break;
  }
  int matched = 0, border = 0;
  for (int k = 0; k < cols * rows; ++k) {
    if (assigned[k] < 0) continue;
    ++matched;
    border += blobs[assigned[k]].touches_border;
  }
  if (matched < cols * rows) {
    det.reason = "target not fully seen: only " + std::to_string(matched) + " of 30 circles found";
    return det;
  }
  if (border > 0) {
    det.reason = "target not fully seen: " + std::to_string(border) + " circle(s) touch the image border";
    return det;
  }
  det.found = true;
  for (int k = 0; k < cols * rows; ++k) det.image_points_px.push_back(blobs[assigned[k]].centre);
  return det;
}

}  // namespace facecap::calib
