// The centre of a cut sticker from the chords parallel to the cut that the occluder leaves whole (cut_blob.h).
#include "facecap/tracking/cut_blob.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <tuple>
#include <utility>
#include <vector>

#include "facecap/core/error.h"

namespace facecap {

void CutBlobOptions::Check() const {
  if (!(min_area_px >= 4)) throw Error("cut blob: min_area_px must be >= 4");
  if (!(min_side_strength >= 0 && min_side_strength <= 1)) throw Error("cut blob: min_side_strength must be in [0, 1]");
  if (!(min_occluder_fraction > 0)) throw Error("cut blob: min_occluder_fraction must be > 0");
  if (!(min_occluder_share >= 0 && min_occluder_share <= 1))
    throw Error("cut blob: min_occluder_share must be in [0, 1]");
  if (!(exclude_px >= 0 && exclude_px <= 5)) throw Error("cut blob: exclude_px must be in [0, 5]");
  if (!(max_rms_px > 0)) throw Error("cut blob: max_rms_px must be > 0");
  if (!(min_missing >= 0 && min_missing < max_missing && max_missing < 1))
    throw Error("cut blob: need 0 <= min_missing < max_missing < 1");
  if (!(min_shift_px >= 0)) throw Error("cut blob: min_shift_px must be >= 0");
  if (!(min_contrast >= 0)) throw Error("cut blob: min_contrast must be >= 0");
}

namespace {

constexpr int kUpsample = 4;  // outline traced at a quarter pixel

// Bilinear sample of a CV_32F map at (x, y) in its own pixel coordinates (clamped to the map).
float Sample(const cv::Mat& map, double x, double y) {
  x = std::clamp(x, 0.0, map.cols - 1.0);
  y = std::clamp(y, 0.0, map.rows - 1.0);
  const int x0 = std::min(static_cast<int>(x), map.cols - 2 < 0 ? 0 : map.cols - 2);
  const int y0 = std::min(static_cast<int>(y), map.rows - 2 < 0 ? 0 : map.rows - 2);
  const int x1 = std::min(x0 + 1, map.cols - 1), y1 = std::min(y0 + 1, map.rows - 1);
  const double fx = x - x0, fy = y - y0;
  const float* r0 = map.ptr<float>(y0);
  const float* r1 = map.ptr<float>(y1);
  return static_cast<float>((1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x1]));
}

// Bilinear sample of channel ch of a CV_8UC3 image at (x, y) (clamped to the image).
float SampleBlue(const cv::Mat& bgr, double x, double y, int ch) {
  x = std::clamp(x, 0.0, bgr.cols - 1.001);
  y = std::clamp(y, 0.0, bgr.rows - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, bgr.cols - 1), y1 = std::min(y0 + 1, bgr.rows - 1);
  const double fx = x - x0, fy = y - y0;
  const auto at = [&](int yy, int xx) { return static_cast<double>(bgr.ptr<cv::Vec3b>(yy)[xx][ch]); };
  return static_cast<float>((1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x1)) +
                            fy * ((1 - fx) * at(y1, x0) + fx * at(y1, x1)));
}

}  // namespace

std::optional<CutBlobFit> FitCutBlob(const cv::Mat& bgr, const MarkerCandidate& blob, const CutBlobOptions& options) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw Error("cut blob: the image is empty or not 8-bit BGR");
  options.Check();
  if (!(blob.area_px >= options.min_area_px) || blob.box.width <= 0 || blob.box.height <= 0 ||
      !blob.centre_px.allFinite())
    return std::nullopt;
  const Eigen::Vector3f dir = blob.marker_bgr - blob.background_bgr;
  const float contrast2 = dir.squaredNorm();
  if (blob.marker_bgr.sum() <= 0 || contrast2 < options.min_contrast * options.min_contrast) return std::nullopt;
  const int margin = 3;
  const cv::Rect box =
      (cv::Rect(blob.box.x - margin, blob.box.y - margin, blob.box.width + 2 * margin, blob.box.height + 2 * margin)) &
      cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (box.width < 4 || box.height < 4 || box.width > 80 || box.height > 80) return std::nullopt;
  // Marker fraction of each pixel against the blob's local background (the detector's rim model),
  // unclamped: an occluder further from the marker's colour than the skin reads negative.
  cv::Mat fraction(box.height, box.width, CV_32F);
  int occluder_pixels = 0;
  for (int y = 0; y < box.height; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(box.y + y) + box.x;
    float* out = fraction.ptr<float>(y);
    for (int x = 0; x < box.width; ++x) {
      const Eigen::Vector3f c(row[x][0], row[x][1], row[x][2]);
      out[x] = (c - blob.background_bgr).dot(dir) / contrast2;
    }
  }
  // Occluder-coloured pixels within 2 px of a marker pixel (a shading gradient across the box
  // reads negative too, but at the box's edge).
  for (int y = 0; y < box.height; ++y)
    for (int x = 0; x < box.width; ++x) {
      if (fraction.at<float>(y, x) > -options.min_occluder_fraction) continue;
      bool near_marker = false;
      for (int dy = -2; dy <= 2 && !near_marker; ++dy)
        for (int dx = -2; dx <= 2 && !near_marker; ++dx) {
          const int yy = y + dy, xx = x + dx;
          near_marker = yy >= 0 && xx >= 0 && yy < box.height && xx < box.width && fraction.at<float>(yy, xx) >= 0.5f;
        }
      occluder_pixels += near_marker;
    }
  // The cheap gate every whole blob on plain skin stops at: no occluder-coloured pixel beside it.
  if (occluder_pixels < 3) return std::nullopt;
  cv::Mat clamped, fine, mask;
  cv::max(cv::min(fraction, 1.0), 0.0, clamped);
  cv::resize(clamped, fine, cv::Size(box.width * kUpsample, box.height * kUpsample), 0, 0, cv::INTER_LINEAR);
  cv::threshold(fine, mask, 0.5, 255, cv::THRESH_BINARY);
  mask.convertTo(mask, CV_8U);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  // The outline holding the blob's centroid (else the largest), in box pixels.
  const cv::Point2f centroid_fine(static_cast<float>((blob.centre_px.x() - box.x + 0.5) * kUpsample - 0.5),
                                  static_cast<float>((blob.centre_px.y() - box.y + 0.5) * kUpsample - 0.5));
  int best = -1;
  double best_area = 0;
  for (size_t k = 0; k < contours.size(); ++k) {
    if (cv::pointPolygonTest(contours[k], centroid_fine, false) >= 0) {
      best = static_cast<int>(k);
      break;
    }
    const double a = cv::contourArea(contours[k]);
    if (a > best_area) best_area = a, best = static_cast<int>(k);
  }
  if (best < 0) return std::nullopt;
  const Eigen::Vector2d centroid_box(blob.centre_px.x() - box.x, blob.centre_px.y() - box.y);
  // Contour points in box pixels, and the ray from the centroid through each.
  std::vector<Eigen::Vector2d> pts, dirs;
  for (size_t j = 0; j < contours[best].size(); j += kUpsample / 2) {  // every half pixel
    const cv::Point& q = contours[best][j];
    const Eigen::Vector2d p((q.x + 0.5) / kUpsample - 0.5, (q.y + 0.5) / kUpsample - 0.5);
    const Eigen::Vector2d d = p - centroid_box;
    if (d.norm() < 1e-6) continue;
    pts.push_back(p);
    dirs.push_back(d.normalized());
  }
  const int n = static_cast<int>(pts.size());
  if (n < 8) return std::nullopt;
  CutBlobFit fit;
  // The side the occluder is on: where the colour just outside the outline (1.5 px out along the
  // ray) is least like the blob's background. That background is the detector's ring plane, which
  // the occluder itself pulls towards its colour, so the skin is then read again from the outline's
  // other side, and the outline's occluded points are those whose outside is further from the
  // marker's colour than that skin (a marker fraction <= -min_occluder_fraction).
  std::vector<Eigen::Vector3f> outside(n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d q = pts[k] + 1.5 * dirs[k] + Eigen::Vector2d(box.x, box.y);
    outside[k] = Eigen::Vector3f(SampleBlue(bgr, q.x(), q.y(), 0), SampleBlue(bgr, q.x(), q.y(), 1),
                                 SampleBlue(bgr, q.x(), q.y(), 2));
  }
  auto side_of = [&](const Eigen::Vector3f& background, std::vector<double>* w) {
    const Eigen::Vector3f to_marker = blob.marker_bgr - background;
    const float c2 = std::max(1.0f, to_marker.squaredNorm());
    double mean_w = 0;
    for (int k = 0; k < n; ++k) {
      (*w)[k] = std::max(0.0f, -(outside[k] - background).dot(to_marker) / c2);
      mean_w += (*w)[k] / n;
    }
    Eigen::Vector2d side = Eigen::Vector2d::Zero();
    double total = 0;
    for (int k = 0; k < n; ++k) side += ((*w)[k] - mean_w) * dirs[k], total += (*w)[k];
    return std::make_pair(side, total);
  };
  std::vector<double> w(n);
  auto [side, total] = side_of(blob.background_bgr, &w);
  if (!(total > 1e-9) || side.norm() / total < options.min_side_strength) return std::nullopt;
  Eigen::Vector3f skin = Eigen::Vector3f::Zero();
  int skin_count = 0;
  for (int k = 0; k < n; ++k)
    if (dirs[k].dot(side.normalized()) < -0.3) skin += outside[k], ++skin_count;
  if (skin_count < 5) return std::nullopt;
  skin /= static_cast<float>(skin_count);
  const Eigen::Vector3f to_marker = blob.marker_bgr - skin;
  if (to_marker.squaredNorm() < options.min_contrast * options.min_contrast) return std::nullopt;
  std::tie(side, total) = side_of(skin, &w);
  fit.side_strength = total > 1e-9 ? side.norm() / total : 0;
  std::vector<char> occluded(n, 0);
  int dark = 0;
  for (int k = 0; k < n; ++k) dark += occluded[k] = w[k] >= options.min_occluder_fraction;
  fit.occluder_share = static_cast<double>(dark) / n;
  if (fit.side_strength < options.min_side_strength || fit.occluder_share < options.min_occluder_share)
    return std::nullopt;
  fit.cut_normal = side.normalized();
  // The outline points moved onto the 0.5 crossing of the fraction against that skin (bilinear),
  // along the ray: the traced mask's pixel centres lie up to a quarter pixel inside it.
  {
    const float c2 = to_marker.squaredNorm();
    for (int y = 0; y < box.height; ++y) {
      const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(box.y + y) + box.x;
      float* out = fraction.ptr<float>(y);
      for (int x = 0; x < box.width; ++x)
        out[x] = (Eigen::Vector3f(row[x][0], row[x][1], row[x][2]) - skin).dot(to_marker) / c2;
    }
  }
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d& u = dirs[k];
    Eigen::Vector2d& p = pts[k];
    double prev_t = -0.75;
    float prev_f = std::clamp(Sample(fraction, p.x() + prev_t * u.x(), p.y() + prev_t * u.y()), 0.0f, 1.0f);
    for (double t = -0.625; t <= 0.75 + 1e-9; t += 0.125) {
      const float f = std::clamp(Sample(fraction, p.x() + t * u.x(), p.y() + t * u.y()), 0.0f, 1.0f);
      if (prev_f >= 0.5f && f < 0.5f) {
        p += (prev_t + (t - prev_t) * (prev_f - 0.5) / std::max(1e-6f, prev_f - f)) * u;
        break;
      }
      prev_t = t, prev_f = f;
    }
  }
  // Points on the image's edge are cut too (the sticker runs out of the picture).
  for (int k = 0; k < n; ++k) {
    const double x = pts[k].x() + box.x, y = pts[k].y() + box.y;
    if (x < 0.5 || y < 0.5 || x > bgr.cols - 1.5 || y > bgr.rows - 1.5) occluded[k] = 1;
  }
  // Chords parallel to the cut edge (direction t), at offsets s along the cut normal from the
  // centroid. For an ellipse the squared chord length is a quadratic in s, largest at the centre
  // (the longest chord in a direction is a diameter), and the chords' midpoints lie on a line (the
  // conjugate diameter): both are fitted to the chords the occluder leaves whole, from the far
  // apex to short of the cut, so the centre follows without the sticker's area. A chord's length
  // is the sum of the marker fraction along it (blur along the chord keeps it).
  const Eigen::Vector2d& nrm = fit.cut_normal;
  const Eigen::Vector2d tan(-nrm.y(), nrm.x());
  std::vector<double> outline_s;
  double reach_t = 0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d d = pts[k] - centroid_box;
    outline_s.push_back(d.dot(nrm));
    reach_t = std::max(reach_t, std::abs(d.dot(tan)));
  }
  const double apex_s = *std::min_element(outline_s.begin(), outline_s.end());
  const double visible_s = *std::max_element(outline_s.begin(), outline_s.end());
  // Chords from the far apex towards the cut, until the first one the occluder reaches: an end
  // whose outside (1.5 px beyond) is occluder-coloured, or a dip below half inside it (a lip
  // curving into the sticker). The chords within exclude_px of it are not used either (blur).
  const double step = 0.25, t_step = 0.5;  // chords every quarter pixel, sampled every half
  std::vector<double> ss, w2, mid;
  double cut_s = visible_s;
  std::vector<float> along;
  for (double s = apex_s + 0.5; s <= visible_s + 1e-9; s += step) {
    double w = 0, wt = 0;
    along.clear();
    for (double t = -reach_t - 1.5; t <= reach_t + 1.5 + 1e-9; t += t_step) {
      const Eigen::Vector2d q = centroid_box + s * nrm + t * tan;
      along.push_back(Sample(fraction, q.x(), q.y()));
      const double f = std::clamp(along.back(), 0.0f, 1.0f);
      w += f * t_step, wt += f * t_step * t;
    }
    int first = -1, last = -1;
    for (int k = 0; k < static_cast<int>(along.size()); ++k)
      if (along[k] >= 0.5f) last = k, first = first < 0 ? k : first;
    if (first < 0) continue;
    bool cut = false;
    for (int k = first; k <= last; ++k) cut |= along[k] < 0.5f;
    const int out = static_cast<int>(std::lround(1.5 / t_step));
    for (int k : {first - out, last + out})
      if (k >= 0 && k < static_cast<int>(along.size())) cut |= along[k] <= -options.min_occluder_fraction;
    if (cut) {
      cut_s = s;
      break;
    }
    if (w < 0.5) continue;
    ss.push_back(s), w2.push_back(w * w), mid.push_back(wt / w);
  }
  const double limit_s = cut_s - options.exclude_px;
  while (!ss.empty() && ss.back() > limit_s + 1e-9) ss.pop_back(), w2.pop_back(), mid.pop_back();
  const int m = static_cast<int>(ss.size());
  fit.uncut_share = visible_s > apex_s ? (limit_s - apex_s) / (visible_s - apex_s) : 0;
  if (m < 6) return std::nullopt;
  // w^2 = a + b s + c s^2 and mid = p + q s, least squares.
  Eigen::MatrixXd A(m, 3);
  Eigen::VectorXd y(m), ym(m);
  for (int k = 0; k < m; ++k) A(k, 0) = 1, A(k, 1) = ss[k], A(k, 2) = ss[k] * ss[k], y[k] = w2[k], ym[k] = mid[k];
  const Eigen::Vector3d abc = A.colPivHouseholderQr().solve(y);
  const Eigen::Vector2d pq = A.leftCols(2).colPivHouseholderQr().solve(ym);
  if (!abc.allFinite() || !pq.allFinite() || !(abc[2] < 0)) return std::nullopt;
  const double centre_s = -abc[1] / (2 * abc[2]);
  const double chord2 = abc[0] - abc[1] * abc[1] / (4 * abc[2]);
  if (!(chord2 > 0)) return std::nullopt;
  const double half_extent = std::sqrt(-chord2 / abc[2]);  // the ellipse's half extent along s
  double rss = 0;
  for (int k = 0; k < m; ++k) rss += std::pow(std::sqrt(std::max(0.0, A.row(k).dot(abc))) - std::sqrt(w2[k]), 2);
  fit.rms_px = std::sqrt(rss / m);
  fit.half_extents_px = {std::sqrt(chord2) / 2, half_extent};
  // The centre must lie among the whole chords (the maximum measured, not extrapolated): a sticker
  // cut by more than half has none through its centre.
  if (!(centre_s > apex_s + 0.5 && centre_s < limit_s - 0.25)) return std::nullopt;
  if (!(fit.rms_px <= options.max_rms_px)) return std::nullopt;
  // Cut: the fitted ellipse reaches beyond the visible outline. The missing share of its area is
  // that of a disc cut at the same normalised offset (an affine map keeps area ratios).
  const double u = std::clamp((visible_s - centre_s) / half_extent, -1.0, 1.0);
  fit.missing = (std::acos(u) - u * std::sqrt(1 - u * u)) / M_PI;
  if (!(fit.missing >= options.min_missing && fit.missing <= options.max_missing)) return std::nullopt;
  const Eigen::Vector2d shift = centre_s * nrm + (pq[0] + pq[1] * centre_s) * tan;
  if (!(shift.dot(nrm) >= options.min_shift_px) ||
      shift.norm() > 0.5 * std::min(fit.half_extents_px[0], fit.half_extents_px[1]))
    return std::nullopt;
  fit.centre_px = blob.centre_px + shift;
  fit.centre_across_cut_px = blob.centre_px + shift.dot(nrm) * nrm;
  return fit;
}

}  // namespace facecap
