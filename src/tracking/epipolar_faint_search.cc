#include "facecap/tracking/epipolar_faint_search.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "facecap/core/error.h"

namespace facecap {

void EpipolarSearchOptions::Check() const {
  if (!(band_half_px > 0 && band_half_px <= 5)) throw Error("epipolar search: band_half_px must be in (0, 5]");
  if (ring_radius_px < 2 || ring_radius_px > 10) throw Error("epipolar search: ring_radius_px must be 2..10");
  if (!(min_fraction > 0 && min_fraction < 1)) throw Error("epipolar search: min_fraction must be in (0, 1)");
  if (!(min_peak >= min_fraction && min_peak <= 1))
    throw Error("epipolar search: min_peak must be in [min_fraction, 1]");
  if (!(peak_sigmas >= 0)) throw Error("epipolar search: peak_sigmas must be >= 0");
  if (!(min_area_px > 0)) throw Error("epipolar search: min_area_px must be positive");
  if (!(max_extent_px >= 1 && max_extent_px <= 15)) throw Error("epipolar search: max_extent_px must be 1..15");
  if (!(min_separation > 0)) throw Error("epipolar search: min_separation must be positive");
  if (!(max_segment_px > 0)) throw Error("epipolar search: max_segment_px must be positive");
}

namespace {

using Colour = Eigen::Vector3f;

// The local background of one pixel: one or two colours (2-means of its ring, means per
// channel) and the noise of one channel (robust scatter of the ring about its colours).
struct RingModel {
  Colour b1{0, 0, 0}, b2{0, 0, 0};
  bool two = false;
  float sigma = 0;
};

constexpr int kMaxRing = 80;  // 8 x the largest ring radius

// Mean of the colours ring[idx[0..count)].
Colour Mean(const Colour* ring, const int* idx, int count) {
  Colour out = Colour::Zero();
  for (int i = 0; i < count; ++i) out += ring[idx[i]];
  return out / static_cast<float>(std::max(count, 1));
}

RingModel FitRing(const std::vector<Colour>& ring_colours) {
  RingModel m;
  const int n = static_cast<int>(ring_colours.size());
  const Colour* ring = ring_colours.data();
  // Split by brightness at its median, then twice: reassign to the nearer colour, take means.
  std::array<float, kMaxRing> lum, sorted;
  for (int i = 0; i < n; ++i) lum[i] = sorted[i] = ring[i].sum();
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.begin() + n);
  const float split = sorted[n / 2];
  std::array<char, kMaxRing> second;
  for (int i = 0; i < n; ++i) second[i] = lum[i] > split;
  std::array<int, kMaxRing> a, b;
  for (int round = 0; round < 3; ++round) {
    int na = 0, nb = 0;
    for (int i = 0; i < n; ++i) second[i] ? (b[nb++] = i) : (a[na++] = i);
    if (na < n / 4 || nb < n / 4) break;
    m.b1 = Mean(ring, a.data(), na), m.b2 = Mean(ring, b.data(), nb), m.two = true;
    for (int i = 0; i < n; ++i) second[i] = (ring[i] - m.b2).squaredNorm() < (ring[i] - m.b1).squaredNorm();
  }
  // Two colours closer than the noise could tell apart are one.
  if (!m.two || (m.b1 - m.b2).norm() < 15.f) {
    for (int i = 0; i < n; ++i) a[i] = i;
    m.b1 = m.b2 = Mean(ring, a.data(), n);
    m.two = false;
  }
  std::array<float, kMaxRing> res;
  for (int i = 0; i < n; ++i) {
    const float d1 = (ring[i] - m.b1).norm();
    res[i] = m.two ? std::min(d1, (ring[i] - m.b2).norm()) : d1;
  }
  std::nth_element(res.begin(), res.begin() + n / 2, res.begin() + n);
  m.sigma = res[n / 2] / 1.538f;  // median of a 3-channel Gaussian residual's norm: 1.538 sigma
  return m;
}

// Nearest point to c on the segment p-q: (parameter in [0, 1], squared distance).
std::pair<float, float> OnSegment(const Colour& c, const Colour& p, const Colour& q) {
  const Colour d = q - p;
  const float d2 = d.squaredNorm();
  const float t = d2 > 1e-6f ? std::clamp((c - p).dot(d) / d2, 0.f, 1.f) : 0.f;
  return {t, (c - p - t * d).squaredNorm()};
}

// Marker fraction of colour c as a convex mix of the marker m and the ring's colours (nearest
// point of the triangle m, b1, b2, or of the segment m, b1 for one colour), and the residual.
std::pair<float, float> MarkerFraction(const Colour& c, const Colour& m, const RingModel& r) {
  if (!r.two) {
    const auto [t, e2] = OnSegment(c, r.b1, m);
    return {t, e2};
  }
  const Colour u = m - r.b2, v = r.b1 - r.b2, w = c - r.b2;
  const float uu = u.dot(u), uv = u.dot(v), vv = v.dot(v), det = uu * vv - uv * uv;
  if (det > 1e-3f * uu * vv) {
    const float al = (vv * u.dot(w) - uv * v.dot(w)) / det, be = (uu * v.dot(w) - uv * u.dot(w)) / det;
    if (al >= 0 && be >= 0 && al + be <= 1) return {al, (w - al * u - be * v).squaredNorm()};
  }
  // On an edge of the triangle: the nearest of the three.
  const auto [t1, e1] = OnSegment(c, r.b2, m);     // marker fraction t1
  const auto [t2, e2] = OnSegment(c, r.b1, m);     // marker fraction t2
  const auto [t3, e3] = OnSegment(c, r.b2, r.b1);  // no marker
  (void)t3;
  if (e1 <= e2 && e1 <= e3) return {t1, e1};
  if (e2 <= e3) return {t2, e2};
  return {0.f, e3};
}

// Distance from the marker's colour to the background's (the point, or the segment b1-b2).
float Separation(const Colour& m, const RingModel& r) {
  return std::sqrt(r.two ? OnSegment(m, r.b1, r.b2).second : (m - r.b1).squaredNorm());
}

}  // namespace

std::optional<MarkerCandidate> FindFaintMarkerOnEpipolar(const cv::Mat& bgr, const Eigen::Vector2d& from_px,
                                                         const Eigen::Vector2d& to_px,
                                                         const Eigen::Vector3f& marker_bgr,
                                                         const EpipolarSearchOptions& o) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw Error("epipolar search: the image must be 8-bit BGR");
  o.Check();
  if (!from_px.allFinite() || !to_px.allFinite() || !marker_bgr.allFinite()) return std::nullopt;
  const double length = (to_px - from_px).norm();
  if (length > o.max_segment_px) return std::nullopt;
  const Eigen::Vector2d dir = length > 1e-3 ? Eigen::Vector2d((to_px - from_px) / length) : Eigen::Vector2d(1, 0);
  // The pixels examined: within band + extent of the segment; their rings must be in the image.
  const int reach = static_cast<int>(std::ceil(o.band_half_px + o.max_extent_px));
  const int R = o.ring_radius_px;
  const int x0 = static_cast<int>(std::floor(std::min(from_px.x(), to_px.x()))) - reach;
  const int y0 = static_cast<int>(std::floor(std::min(from_px.y(), to_px.y()))) - reach;
  const int x1 = static_cast<int>(std::ceil(std::max(from_px.x(), to_px.x()))) + reach;
  const int y1 = static_cast<int>(std::ceil(std::max(from_px.y(), to_px.y()))) + reach;
  if (x0 - R < 0 || y0 - R < 0 || x1 + R >= bgr.cols || y1 + R >= bgr.rows) return std::nullopt;
  const int w = x1 - x0 + 1, h = y1 - y0 + 1;
  auto pixel = [&](int x, int y) {
    const uint8_t* p = bgr.ptr<uint8_t>(y) + 3 * x;
    return Colour(p[0], p[1], p[2]);
  };
  auto to_segment = [&](double x, double y) {
    const Eigen::Vector2d q(x - from_px.x(), y - from_px.y());
    const double t = std::clamp(q.dot(dir), 0.0, length);
    return (q - t * dir).norm();
  };
  // Per pixel, lazily: marker fraction (0 where the residual says it is no marker/background mix)
  // and its noise.
  std::vector<float> fraction(static_cast<size_t>(w) * h, -1.f), noise(fraction.size(), 0.f);
  std::vector<Colour> ring;
  ring.reserve(8 * R);
  Colour peak_background = Colour::Zero();
  auto evaluate = [&](int x, int y) {
    const size_t idx = static_cast<size_t>(y - y0) * w + (x - x0);
    if (fraction[idx] >= 0) return idx;
    ring.clear();
    for (int k = -R; k <= R; ++k) {
      ring.push_back(pixel(x + k, y - R)), ring.push_back(pixel(x + k, y + R));
      if (k > -R && k < R) ring.push_back(pixel(x - R, y + k)), ring.push_back(pixel(x + R, y + k));
    }
    const RingModel model = FitRing(ring);
    const float sep = Separation(marker_bgr, model);
    float f = 0.f;
    noise[idx] = 1.f;  // nothing readable: no separation
    if (sep >= static_cast<float>(o.min_separation)) {
      const auto [a, e2] = MarkerFraction(pixel(x, y), marker_bgr, model);
      const float max_e = 8.f + 0.1f * sep + 2.f * model.sigma;
      if (e2 <= max_e * max_e) f = a;
      noise[idx] = model.sigma / sep;
    }
    fraction[idx] = f;
    return idx;
  };
  // The strongest pixel within the band that passes its noise floor.
  int peak_x = -1, peak_y = -1;
  float best = 0;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      if (to_segment(x, y) > o.band_half_px) continue;
      const size_t idx = evaluate(x, y);
      const float f = fraction[idx];
      if (f > best && f >= std::max(static_cast<float>(o.min_peak), static_cast<float>(o.peak_sigmas) * noise[idx]))
        best = f, peak_x = x, peak_y = y;
    }
  if (peak_x < 0) return std::nullopt;
  {
    // The background under the peak, for the candidate.
    ring.clear();
    for (int k = -R; k <= R; ++k)
      ring.push_back(pixel(peak_x + k, peak_y - R)), ring.push_back(pixel(peak_x + k, peak_y + R));
    peak_background = FitRing(ring).b1;
  }
  // Its component: 8-connected pixels holding at least half the peak (and twice their noise).
  const float grow_min = std::max(static_cast<float>(o.min_fraction), 0.5f * best);
  std::vector<char> in(fraction.size(), 0);
  std::vector<std::pair<int, int>> stack = {{peak_x, peak_y}};
  in[static_cast<size_t>(peak_y - y0) * w + (peak_x - x0)] = 1;
  double sw = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  int bx0 = peak_x, by0 = peak_y, bx1 = peak_x, by1 = peak_y;
  const int extent = static_cast<int>(std::floor(o.max_extent_px));
  while (!stack.empty()) {
    const auto [x, y] = stack.back();
    stack.pop_back();
    const double a = fraction[static_cast<size_t>(y - y0) * w + (x - x0)];
    const double dx = x - peak_x, dy = y - peak_y;
    sw += a, sx += a * dx, sy += a * dy, sxx += a * dx * dx, syy += a * dy * dy, sxy += a * dx * dy;
    bx0 = std::min(bx0, x), by0 = std::min(by0, y), bx1 = std::max(bx1, x), by1 = std::max(by1, y);
    for (int ny = y - 1; ny <= y + 1; ++ny)
      for (int nx = x - 1; nx <= x + 1; ++nx) {
        if (nx < x0 || ny < y0 || nx > x1 || ny > y1) continue;
        const size_t j = evaluate(nx, ny);
        if (in[j] || fraction[j] < std::max(grow_min, 2.f * noise[j])) continue;
        // Reaching past the extent: an edge or a larger thing, not a faint sticker.
        if (std::abs(nx - peak_x) > extent || std::abs(ny - peak_y) > extent) return std::nullopt;
        in[j] = 1;
        stack.push_back({nx, ny});
      }
  }
  if (sw < o.min_area_px) return std::nullopt;
  const double mx = sx / sw, my = sy / sw;
  Eigen::Vector2d centre(peak_x + mx, peak_y + my);
  // Onto the line: across it the other view has measured the marker already.
  if (length > 1e-3) {
    const double t = (centre - from_px).dot(dir);
    if (t < -o.band_half_px || t > length + o.band_half_px) return std::nullopt;
    centre = from_px + t * dir;
  }
  const double cxx = sxx / sw - mx * mx + 1.0 / 12, cyy = syy / sw - my * my + 1.0 / 12, cxy = sxy / sw - mx * my;
  const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
  const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
  const double l1 = tr / 2 + disc, l2 = std::max(1e-6, tr / 2 - disc);
  MarkerCandidate m;
  m.centre_px = centre;
  m.area_px = sw;
  m.elongation = std::sqrt(l1 / l2);
  m.fill = sw / (4 * M_PI * std::sqrt(l1 * l2));
  m.mean_score = 0;
  m.box = cv::Rect(bx0, by0, bx1 - bx0 + 1, by1 - by0 + 1);
  m.background_bgr = peak_background;
  m.faint = true;
  m.on_epipolar = true;
  return m;
}

}  // namespace facecap
