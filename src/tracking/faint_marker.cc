#include "facecap/tracking/faint_marker.h"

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
  // Background: the per-channel median of the window's border (robust to a neighbour or a crease).
  std::array<std::vector<float>, 3> border;
  for (int i = 0; i < side; ++i)
    for (const auto& [x, y] : {std::pair{x0 + i, y0}, std::pair{x0 + i, y0 + side - 1}, std::pair{x0, y0 + i},
                               std::pair{x0 + side - 1, y0 + i}}) {
      const uint8_t* p = bgr.ptr<uint8_t>(y) + 3 * x;
      for (int k = 0; k < 3; ++k) border[k].push_back(p[k]);
    }
  Eigen::Vector3f bg;
  for (int k = 0; k < 3; ++k) {
    auto& v = border[k];
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    bg[k] = v[v.size() / 2];
  }
  const Eigen::Vector3f d = marker_bgr - bg;
  const float d2 = d.squaredNorm();
  if (d2 < static_cast<float>(o.min_contrast * o.min_contrast)) return std::nullopt;
  // Fraction of marker colour per pixel, 0 where the residual says it is not a marker/skin mix.
  const float max_e = 8.f + 0.1f * std::sqrt(d2);
  std::vector<float> a(static_cast<size_t>(side) * side, 0.f);
  for (int y = 1; y < side - 1; ++y) {
    const uint8_t* row = bgr.ptr<uint8_t>(y0 + y) + 3 * x0;
    for (int x = 1; x < side - 1; ++x) {
      const Eigen::Vector3f c(row[3 * x] - bg[0], row[3 * x + 1] - bg[1], row[3 * x + 2] - bg[2]);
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
  if (seed < 0 || best < static_cast<float>(o.min_peak)) return std::nullopt;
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
        if (in[j] || a[j] <= 0) continue;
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
