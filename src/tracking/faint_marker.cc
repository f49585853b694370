#include "facecap/tracking/faint_marker.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "facecap/core/error.h"

namespace facecap {

void FaintMarkerOptions::Check() const {
  if (half_window_px < 3 || half_window_px > 20) throw Error("faint marker: half_window_px must be 3..20");
  if (!(max_offset_px > 0 && max_offset_px < half_window_px))
    throw Error("faint marker: max_offset_px must be in (0, half_window_px)");
  if (!(min_fraction > 0 && min_fraction < 1)) throw Error("faint marker: min_fraction must be in (0, 1)");
  if (!(min_peak >= min_fraction && min_peak <= 1)) throw Error("faint marker: min_peak must be in [min_fraction, 1]");
  if (!(min_area_px > 0)) throw Error("faint marker: min_area_px must be positive");
  if (!(min_contrast > 0)) throw Error("faint marker: min_contrast must be positive");
}

std::optional<MarkerCandidate> FindFaintMarker(const cv::Mat& bgr, const Eigen::Vector2d& predicted_px,
                                               const Eigen::Vector3f& marker_bgr, const FaintMarkerOptions& o) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw Error("faint marker: the image must be 8-bit BGR");
  o.Check();
  if (!predicted_px.allFinite() || !marker_bgr.allFinite()) return std::nullopt;
  const int h = o.half_window_px, side = 2 * h + 1;
  const int x0 = static_cast<int>(std::lround(predicted_px.x())) - h;
  const int y0 = static_cast<int>(std::lround(predicted_px.y())) - h;
  if (x0 < 0 || y0 < 0 || x0 + side > bgr.cols || y0 + side > bgr.rows) return std::nullopt;
  // Background: a plane per channel, b(x, y) = b0 + bx x + by y about the window's centre, fitted
  // to the window's border and refitted without the border pixels far from the first fit (a
  // neighbour, a crease). A plane, not a constant: on the shaded side of a face the skin darkens
  // across the window, and a constant background reads that gradient as marker colour.
  const int border_count = side * 4 - 4;
  std::vector<float> bxs, bys;
  std::array<std::vector<float>, 3> border;
  bxs.reserve(border_count), bys.reserve(border_count);
  for (int k = 0; k < 3; ++k) border[k].reserve(border_count);
  auto add = [&](int x, int y) {
    const uint8_t* p = bgr.ptr<uint8_t>(y0 + y) + 3 * (x0 + x);
    bxs.push_back(static_cast<float>(x - h)), bys.push_back(static_cast<float>(y - h));
    for (int k = 0; k < 3; ++k) border[k].push_back(p[k]);
  };
  for (int i = 0; i < side; ++i) add(i, 0), add(i, side - 1);
  for (int i = 1; i < side - 1; ++i) add(0, i), add(side - 1, i);
  // Start from the per-channel median (a constant), then fit the plane to the border pixels near
  // it, twice.
  Eigen::Matrix3f plane = Eigen::Matrix3f::Zero();  // rows: channel; columns: b0, bx, by
  const auto background = [&plane](int k, float x, float y) { return plane(k, 0) + plane(k, 1) * x + plane(k, 2) * y; };
  for (int k = 0; k < 3; ++k) {
    std::vector<float> v = border[k];
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    plane(k, 0) = v[v.size() / 2];
  }
  const size_t nb = bxs.size();
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d B = Eigen::Matrix3d::Zero();  // columns: channel
    int used = 0;
    for (size_t i = 0; i < nb; ++i) {
      float e2 = 0;
      for (int k = 0; k < 3; ++k) {
        const float e = border[k][i] - background(k, bxs[i], bys[i]);
        e2 += e * e;
      }
      if (e2 > 30.f * 30.f) continue;
      const Eigen::Vector3d r(1.0, bxs[i], bys[i]);
      A += r * r.transpose();
      for (int k = 0; k < 3; ++k) B.col(k) += r * border[k][i];
      ++used;
    }
    if (used < 12 || std::abs(A.determinant()) < 1e-6) break;
    const Eigen::Matrix3d X = A.ldlt().solve(B);  // rows: b0, bx, by
    plane = X.transpose().cast<float>();
  }
  const Eigen::Vector3f bg = plane.col(0);
  const Eigen::Vector3f d = marker_bgr - bg;
  const float d2 = d.squaredNorm();
  if (d2 < static_cast<float>(o.min_contrast * o.min_contrast)) return std::nullopt;
  // The noise of a fraction: the border's scatter about the plane along the marker's colour
  // direction, over the contrast (robust: the median absolute residual x 1.4826).
  std::vector<float> along(nb);
  const Eigen::Vector3f d_unit = d / std::sqrt(std::max(d2, 1e-6f));
  for (size_t i = 0; i < nb; ++i) {
    Eigen::Vector3f e;
    for (int k = 0; k < 3; ++k) e[k] = border[k][i] - background(k, bxs[i], bys[i]);
    along[i] = std::abs(e.dot(d_unit));
  }
  std::nth_element(along.begin(), along.begin() + nb / 2, along.end());
  const float fraction_noise = 1.4826f * along[nb / 2] / std::sqrt(std::max(d2, 1e-6f));
  // Fraction of marker colour per pixel, 0 where the residual says it is not a marker/skin mix.
  const float max_e = 8.f + 0.1f * std::sqrt(d2);
  std::vector<float> a(static_cast<size_t>(side) * side, 0.f);
  for (int y = 1; y < side - 1; ++y) {
    const uint8_t* row = bgr.ptr<uint8_t>(y0 + y) + 3 * x0;
    for (int x = 1; x < side - 1; ++x) {
      const float fx = static_cast<float>(x - h), fy = static_cast<float>(y - h);
      Eigen::Vector3f c;
      for (int k = 0; k < 3; ++k) c[k] = row[3 * x + k] - background(k, fx, fy);
      const float dot = c.dot(d), f = dot / d2;
      const float e2 = c.squaredNorm() - f * dot;
      if (f >= static_cast<float>(o.min_fraction) && e2 <= max_e * max_e) a[y * side + x] = std::min(1.f, f);
    }
  }
  // The strongest pixel near the prediction, and its 8-connected component.
  const double cx = predicted_px.x() - x0, cy = predicted_px.y() - y0;
  int seed = -1;
  float best = 0;
  for (int y = 1; y < side - 1; ++y)
    for (int x = 1; x < side - 1; ++x) {
      const float v = a[y * side + x];
      if (v > best && (x - cx) * (x - cx) + (y - cy) * (y - cy) <= o.max_offset_px * o.max_offset_px)
        best = v, seed = y * side + x;
    }
  // A peak the noise could make (4 sigma) is no sticker.
  if (seed < 0 || best < std::max(static_cast<float>(o.min_peak), 4.f * fraction_noise)) return std::nullopt;
  // The component: pixels holding at least half the peak's fraction (a sticker at the face's
  // silhouette sits beside the dark background, which a skin-to-marker mix reads as a weak
  // fraction; the sticker's own pixels hold more).
  const float grow_min = std::max({static_cast<float>(o.min_fraction), 0.5f * best, 2.f * fraction_noise});
  std::vector<int> stack = {seed};
  std::vector<char> in(a.size(), 0);
  in[seed] = 1;
  double sw = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  int bx0 = side, by0 = side, bx1 = -1, by1 = -1;
  bool touches_border = false;
  while (!stack.empty()) {
    const int idx = stack.back();
    stack.pop_back();
    const int x = idx % side, y = idx / side;
    const double w = a[idx];
    sw += w, sx += w * x, sy += w * y, sxx += w * x * x, syy += w * y * y, sxy += w * x * y;
    bx0 = std::min(bx0, x), by0 = std::min(by0, y), bx1 = std::max(bx1, x), by1 = std::max(by1, y);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = x + dx, yy = y + dy;
        if (xx < 1 || yy < 1 || xx >= side - 1 || yy >= side - 1) continue;
        const int j = yy * side + xx;
        if (in[j] || a[j] < grow_min) continue;
        if (xx == 1 || yy == 1 || xx == side - 2 || yy == side - 2) touches_border = true;
        in[j] = 1;
        stack.push_back(j);
      }
  }
  // A component reaching the window's edge is something larger (an edge, a lip), not a faint sticker.
  if (touches_border || sw < o.min_area_px) return std::nullopt;
  MarkerCandidate m;
  const double mx = sx / sw, my = sy / sw;
  const double cxx = sxx / sw - mx * mx + 1.0 / 12, cyy = syy / sw - my * my + 1.0 / 12, cxy = sxy / sw - mx * my;
  const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
  const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
  const double l1 = tr / 2 + disc, l2 = std::max(1e-6, tr / 2 - disc);
  m.centre_px = Eigen::Vector2d(x0 + mx, y0 + my);
  m.area_px = sw;
  m.elongation = std::sqrt(l1 / l2);
  m.fill = sw / (4 * M_PI * std::sqrt(l1 * l2));
  m.mean_score = 0;
  m.box = cv::Rect(x0 + bx0, y0 + by0, bx1 - bx0 + 1, by1 - by0 + 1);
  m.background_bgr = bg;
  m.faint = true;
  return m;
}

}  // namespace facecap
