#include "facecap/tracking/marker_detector.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "facecap/core/error.h"

namespace facecap {
namespace {

struct Run {
  int y, x0, x1;  // inclusive
  int label;
};

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

void Unite(std::vector<int>& parent, int a, int b) {
  a = Find(parent, a);
  b = Find(parent, b);
  if (a != b) parent[std::max(a, b)] = std::min(a, b);
}

// Row-run connected components (8-connectivity) of a binary w x h mask (non-zero = set).
// Fills `runs` with labels already resolved to their roots (0..n-1, compact); returns n.
int LabelRuns(const uint8_t* mask, int w, int h, std::vector<Run>* runs, std::vector<int>* parent) {
  runs->clear();
  parent->clear();
  size_t prev_begin = 0, prev_end = 0;
  for (int y = 0; y < h; ++y) {
    const uint8_t* row = mask + static_cast<size_t>(y) * w;
    const size_t cur_begin = runs->size();
    int x = 0;
    while (x < w) {
      // Skip zeros eight at a time.
      while (x + 8 <= w) {
        uint64_t word;
        std::memcpy(&word, row + x, 8);
        if (word) break;
        x += 8;
      }
      while (x < w && !row[x]) ++x;
      if (x >= w) break;
      const int x0 = x;
      while (x < w && row[x]) ++x;
      const int label = static_cast<int>(parent->size());
      parent->push_back(label);
      runs->push_back({y, x0, x - 1, label});
    }
    const size_t cur_end = runs->size();
    // Join with overlapping runs of the previous row (8-connected: touching diagonally counts).
    size_t p = prev_begin;
    for (size_t c = cur_begin; c < cur_end; ++c) {
      Run& cr = (*runs)[c];
      while (p < prev_end && (*runs)[p].x1 < cr.x0 - 1) ++p;
      for (size_t q = p; q < prev_end && (*runs)[q].x0 <= cr.x1 + 1; ++q)
        Unite(*parent, cr.label, (*runs)[q].label);
    }
    prev_begin = cur_begin;
    prev_end = cur_end;
  }
  // Compact root labels.
  std::vector<int> compact(parent->size(), -1);
  int n = 0;
  for (Run& r : *runs) {
    const int root = Find(*parent, r.label);
    if (compact[root] < 0) compact[root] = n++;
    r.label = compact[root];
  }
  return n;
}

bool BoxesWithin(const cv::Rect& a, const cv::Rect& b, double gap) {
  const double dx = std::max({0, a.x - (b.x + b.width - 1), b.x - (a.x + a.width - 1)}) ;
  const double dy = std::max({0, a.y - (b.y + b.height - 1), b.y - (a.y + a.height - 1)});
  return std::hypot(std::max(0.0, dx - 1), std::max(0.0, dy - 1)) <= gap;
}

// Merges overlapping rectangles until none overlap.
void MergeOverlapping(std::vector<cv::Rect>* rects) {
  bool changed = true;
  while (changed) {
    changed = false;
    for (size_t i = 0; i < rects->size() && !changed; ++i)
      for (size_t j = i + 1; j < rects->size(); ++j)
        if (((*rects)[i] & (*rects)[j]).area() > 0) {
          (*rects)[i] |= (*rects)[j];
          rects->erase(rects->begin() + j);
          changed = true;
          break;
        }
  }
}

}  // namespace

struct MarkerDetector::Component {
  double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;  // window coordinates, inclusive
  int parent = -1;                                    // merged into (component merging)
  bool core = false;                                  // holds a pixel surviving the median
};

void DetectionOptions::Check() const {
  if (search_step < 1 || search_step > 4) throw Error("detection: search_step must be 1..4");
  if (region_step < 1 || region_step > 4) throw Error("detection: region_step must be 1..4");
  if (!(min_area_px >= 1 && max_area_px > min_area_px))
    throw Error("detection: need 1 <= min_area_px < max_area_px");
  if (!(max_elongation >= 1)) throw Error("detection: max_elongation must be >= 1");
  if (!(min_coreless_elongation >= 1)) throw Error("detection: min_coreless_elongation must be >= 1");
  if (!(min_fill >= 0 && min_fill <= 1)) throw Error("detection: min_fill must be in [0, 1]");
  if (!(merge_distance_px >= 0)) throw Error("detection: merge_distance_px must be >= 0");
  if (!(merge_max_elongation >= 1)) throw Error("detection: merge_max_elongation must be >= 1");
  if (window_margin_px < 1 || window_margin_px > 32)
    throw Error("detection: window_margin_px must be 1..32");
}

MarkerDetector::MarkerDetector(DetectionOptions options) : options_(options) { options_.Check(); }

static void CheckInputs(const cv::Mat& bgr, const ColourPredicate& predicate) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw Error("marker detection: the image must be a non-empty 8-bit BGR image");
  if (!predicate.IsTrained()) throw Error("marker detection: the colour predicate is not trained");
}

void MarkerDetector::CoarseWindows(const cv::Mat& bgr, const uint8_t* lut, const std::vector<cv::Rect>& areas,
                                   int s, std::vector<cv::Rect>* windows) {
  // One coarse grid (every s-th pixel of every s-th row, from the image origin) over the union
  // of the areas; a cell shared by overlapping areas is evaluated once.
  int gx0 = 1 << 30, gy0 = 1 << 30, gx1 = -1, gy1 = -1;
  for (const cv::Rect& r : areas) {
    gx0 = std::min(gx0, (r.x + s - 1) / s);
    gy0 = std::min(gy0, (r.y + s - 1) / s);
    gx1 = std::max(gx1, (r.x + r.width - 1) / s);
    gy1 = std::max(gy1, (r.y + r.height - 1) / s);
  }
  if (gx1 < gx0 || gy1 < gy0) return;
  const int cw = gx1 - gx0 + 1, ch = gy1 - gy0 + 1;
  const size_t cells = static_cast<size_t>(cw) * ch;
  coarse_row_.resize(cells);
  const bool single = areas.size() == 1;
  if (!single) {
    std::fill(coarse_row_.begin(), coarse_row_.end(), 0);
    visited_.assign(cells, 0);
  }
  const int step = 3 * s;
  for (const cv::Rect& r : areas) {
    const int ax0 = (r.x + s - 1) / s, ay0 = (r.y + s - 1) / s;
    const int ax1 = (r.x + r.width - 1) / s, ay1 = (r.y + r.height - 1) / s;
    for (int cy = ay0; cy <= ay1; ++cy) {
      const uint8_t* p = bgr.ptr<uint8_t>(cy * s) + 3 * s * ax0;
      const size_t o = static_cast<size_t>(cy - gy0) * cw - gx0;
      uint8_t* m = coarse_row_.data() + o;
      if (single) {
        for (int cx = ax0; cx <= ax1; ++cx, p += step) m[cx] = lut[ColourPredicate::LutIndex(p[0], p[1], p[2])];
      } else {
        uint8_t* v = visited_.data() + o;
        for (int cx = ax0; cx <= ax1; ++cx, p += step) {
          if (v[cx]) continue;
          v[cx] = 1;
          m[cx] = lut[ColourPredicate::LutIndex(p[0], p[1], p[2])];
        }
      }
    }
  }
  const cv::Rect area(gx0 * s, gy0 * s, cw * s, ch * s);
  std::vector<Run> runs_;
  const int n = LabelRuns(coarse_row_.data(), cw, ch, &runs_, &parent_);
  if (n == 0) return;
  bounds_.assign(5 * static_cast<size_t>(n), 0);
  for (int i = 0; i < n; ++i) bounds_[5 * i] = 1 << 30, bounds_[5 * i + 1] = 1 << 30, bounds_[5 * i + 2] = -1, bounds_[5 * i + 3] = -1;
  for (const Run& r : runs_) {
    int* b = &bounds_[5 * static_cast<size_t>(r.label)];
    b[0] = std::min(b[0], r.x0);
    b[1] = std::min(b[1], r.y);
    b[2] = std::max(b[2], r.x1);
    b[3] = std::max(b[3], r.y);
    b[4] += r.x1 - r.x0 + 1;
  }
  const cv::Rect image(0, 0, bgr.cols, bgr.rows);
  const int pad = s + options_.window_margin_px;
  for (int i = 0; i < n; ++i) {
    const int* b = &bounds_[5 * static_cast<size_t>(i)];
    const double area_estimate = static_cast<double>(b[4]) * s * s;
    // No lower bound: one predicate-positive pixel may be a sticker seen edge-on whose rim (a
    // marker/skin mix the predicate rejects) carries most of its weighted area; the fine stage gates.
    if (area_estimate > 3.0 * options_.max_area_px) continue;
    cv::Rect w(area.x + b[0] * s - pad, area.y + b[1] * s - pad, (b[2] - b[0] + 1) * s + 2 * pad,
               (b[3] - b[1] + 1) * s + 2 * pad);
    w &= image;
    if (w.area() > 0) windows->push_back(w);
  }
}

std::vector<MarkerCandidate> MarkerDetector::Detect(const cv::Mat& bgr,
                                                    const ColourPredicate& predicate) {
  CheckInputs(bgr, predicate);
  std::vector<cv::Rect> windows;
  CoarseWindows(bgr, predicate.Lut(), {cv::Rect(0, 0, bgr.cols, bgr.rows)}, options_.search_step, &windows);
  MergeOverlapping(&windows);
  std::vector<MarkerCandidate> out;
  for (const cv::Rect& w : windows) DetectInWindow(bgr, predicate.Lut(), w, 0, &out);
  return out;
}

std::vector<MarkerCandidate> MarkerDetector::DetectInRegions(const cv::Mat& bgr,
                                                             const ColourPredicate& predicate,
                                                             const std::vector<cv::Rect>& regions) {
  CheckInputs(bgr, predicate);
  const cv::Rect image(0, 0, bgr.cols, bgr.rows);
  // The coarse search runs in each region; the fine stage in small windows around what it found
  // (a blob seen from two regions gives one window after merging).
  std::vector<cv::Rect> areas, windows;
  for (const cv::Rect& r : regions) {
    const cv::Rect clipped = r & image;
    if (clipped.width >= 3 && clipped.height >= 3) areas.push_back(clipped);
  }
  if (!areas.empty()) CoarseWindows(bgr, predicate.Lut(), areas, options_.region_step, &windows);
  MergeOverlapping(&windows);
  std::vector<MarkerCandidate> found, out;
  for (const cv::Rect& w : windows) DetectInWindow(bgr, predicate.Lut(), w, 0, &found);
  for (const MarkerCandidate& m : found) {
    bool dup = false;
    for (const MarkerCandidate& o : out) dup |= (o.centre_px - m.centre_px).squaredNorm() < 1.0;
    if (!dup) out.push_back(m);
  }
  return out;
}

void MarkerDetector::DetectInWindow(const cv::Mat& bgr, const uint8_t* lut, const cv::Rect& win,
                                    int depth, std::vector<MarkerCandidate>* out) {
  const bool regrow = depth == 0;
  Scratch& scratch = scratch_[depth];
  std::vector<uint8_t>& score_ = scratch.score;
  std::vector<uint8_t>& binary_ = scratch.binary;
  std::vector<uint8_t>& filtered_ = scratch.filtered;
  std::vector<uint8_t>& dilated_ = scratch.dilated;
  std::vector<uint8_t>& eroded_ = scratch.eroded;
  std::vector<int>& parent_ = scratch.parent;
  const int w = win.width, h = win.height;
  const size_t size = static_cast<size_t>(w) * h;
  score_.resize(size);
  binary_.resize(size);
  filtered_.resize(size);
  dilated_.resize(size);
  eroded_.resize(size);
  for (int y = 0; y < h; ++y) {
    const uint8_t* p = bgr.ptr<uint8_t>(win.y + y) + 3 * win.x;
    uint8_t* sc = score_.data() + static_cast<size_t>(y) * w;
    uint8_t* b = binary_.data() + static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x, p += 3) {
      sc[x] = lut[ColourPredicate::LutIndex(p[0], p[1], p[2])];
      b[x] = sc[x] != 0;
    }
  }
  std::vector<uint8_t>& pad = scratch.tmp;  // one row with two zero pixels on either side
  pad.assign(static_cast<size_t>(w) + 4, 0);
  uint8_t* padded = pad.data() + 2;
  if (options_.median_filter) {
    // 3x3 median of a binary mask = majority (>= 5 of 9); outside the window counts as 0.
    for (int y = 0; y < h; ++y) {
      const uint8_t* mid = &binary_[y * static_cast<size_t>(w)];
      const uint8_t* up = y > 0 ? mid - w : nullptr;
      const uint8_t* dn = y + 1 < h ? mid + w : nullptr;
      for (int x = 0; x < w; ++x) padded[x] = mid[x] + (up ? up[x] : 0) + (dn ? dn[x] : 0);
      uint8_t* f = &filtered_[y * static_cast<size_t>(w)];
      for (int x = 0; x < w; ++x) f[x] = (padded[x - 1] + padded[x] + padded[x + 1]) >= 5;
    }
  } else {
    filtered_ = binary_;
  }
  // The raw mask dilated by two pixels (separable max): the rim searched around each component.
  for (int y = 0; y < h; ++y) {
    uint8_t* d = &dilated_[static_cast<size_t>(y) * w];
    std::fill(d, d + w, 0);
    for (int k = std::max(0, y - 2); k <= std::min(h - 1, y + 2); ++k) {
      const uint8_t* b = &binary_[static_cast<size_t>(k) * w];
      for (int x = 0; x < w; ++x) d[x] |= b[x];
    }
    std::copy(d, d + w, padded);
    for (int x = 0; x < w; ++x) d[x] = padded[x - 2] | padded[x - 1] | padded[x] | padded[x + 1] | padded[x + 2];
  }
  // Interior pixels: set with all four neighbours set (the mask eroded by a cross).
  for (int y = 0; y < h; ++y) {
    const uint8_t* b = &binary_[static_cast<size_t>(y) * w];
    uint8_t* e = &eroded_[static_cast<size_t>(y) * w];
    if (y == 0 || y == h - 1) {
      std::fill(e, e + w, 0);
      continue;
    }
    const uint8_t* up = b - w;
    const uint8_t* dn = b + w;
    e[0] = e[w - 1] = 0;
    for (int x = 1; x < w - 1; ++x) e[x] = b[x] & b[x - 1] & b[x + 1] & up[x] & dn[x];
  }
  // Components of the raw mask; the median-filtered mask decides which of them are specks.
  std::vector<Run> runs;
  const int n = LabelRuns(binary_.data(), w, h, &runs, &parent_);
  if (n == 0) return;
  std::vector<Component> comps(n);
  for (size_t i = 0; i < runs.size(); ++i) {
    const Run& r = runs[i];
    Component& c = comps[r.label];
    const double len = r.x1 - r.x0 + 1;
    const double sum_x = len * (r.x0 + r.x1) / 2.0;
    // sum of x^2 for x = x0..x1
    auto sq = [](double k) { return k * (k + 1) * (2 * k + 1) / 6.0; };
    const double sum_xx = sq(r.x1) - sq(r.x0 - 1);
    c.n += len;
    c.sx += sum_x;
    c.sy += len * r.y;
    c.sxx += sum_xx;
    c.syy += len * r.y * r.y;
    c.sxy += sum_x * r.y;
    c.x0 = std::min(c.x0, r.x0);
    c.x1 = std::max(c.x1, r.x1);
    c.y0 = std::min(c.y0, r.y);
    c.y1 = std::max(c.y1, r.y);
    if (!c.core)
      for (int x = r.x0; x <= r.x1; ++x)
        if (filtered_[static_cast<size_t>(r.y) * w + x]) {
          c.core = true;
          break;
        }
  }
  // Merge nearby components of the same colour (Algorithm 1, line 5): a sticker split by a
  // highlight or a crease becomes one candidate again. Two neighbouring stickers stay apart: a
  // merge is made only when the union is still round (two touching discs have elongation 2.2).
  if (options_.merge_distance_px > 0 && n > 1) {
    auto box = [](const Component& c) { return cv::Rect(c.x0, c.y0, c.x1 - c.x0 + 1, c.y1 - c.y0 + 1); };
    bool merged = true;
    while (merged) {
      merged = false;
      for (int i = 0; i < n && !merged; ++i) {
        if (comps[i].n <= 0) continue;
        for (int j = i + 1; j < n; ++j) {
          Component& a = comps[i];
          Component& b = comps[j];
          if (b.n <= 0 || !BoxesWithin(box(a), box(b), options_.merge_distance_px)) continue;
          Component u = a;
          u.n += b.n; u.sx += b.sx; u.sy += b.sy; u.sxx += b.sxx; u.syy += b.syy; u.sxy += b.sxy;
          if (u.n > options_.max_area_px) continue;
          const double mx = u.sx / u.n, my = u.sy / u.n;
          const double cxx = u.sxx / u.n - mx * mx + 1.0 / 12, cyy = u.syy / u.n - my * my + 1.0 / 12;
          const double cxy = u.sxy / u.n - mx * my;
          const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
          const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
          const double el = std::sqrt((tr / 2 + disc) / std::max(1e-6, tr / 2 - disc));
          if (el > options_.merge_max_elongation) continue;
          u.x0 = std::min(a.x0, b.x0); u.x1 = std::max(a.x1, b.x1);
          u.y0 = std::min(a.y0, b.y0); u.y1 = std::max(a.y1, b.y1);
          u.core = a.core || b.core;
          a = std::move(u);
          b.n = 0;
          merged = true;
        }
      }
    }
  }

  const cv::Rect image(0, 0, bgr.cols, bgr.rows);
  for (Component& c : comps) {
    if (c.n <= 0) continue;
    // A component cut by the window's edge (not the image's) gets a second look in a larger window.
    const bool cut = (c.x0 == 0 && win.x > 0) || (c.y0 == 0 && win.y > 0) ||
                     (c.x1 == w - 1 && win.x + w < bgr.cols) || (c.y1 == h - 1 && win.y + h < bgr.rows);
    if (cut && regrow) {
      const int grow = std::max(8, std::max(c.x1 - c.x0, c.y1 - c.y0));
      cv::Rect bigger(win.x + c.x0 - grow, win.y + c.y0 - grow, c.x1 - c.x0 + 1 + 2 * grow,
                      c.y1 - c.y0 + 1 + 2 * grow);
      bigger &= image;
      // The grown window re-finds this component; drop candidates it would duplicate later.
      std::vector<MarkerCandidate> again;
      DetectInWindow(bgr, lut, bigger, depth + 1, &again);
      const Eigen::Vector2d own((c.sx / c.n) + win.x, (c.sy / c.n) + win.y);
      for (const MarkerCandidate& m : again) {
        if ((m.centre_px - own).norm() > 0.5 * grow + 2) continue;  // only this component's
        bool dup = false;
        for (const MarkerCandidate& o : *out) dup |= (o.centre_px - m.centre_px).norm() < 1.0;
        if (!dup) out->push_back(m);
      }
      continue;
    }
    if (c.n > options_.max_area_px) continue;
    // A 3x3-majority core (the median filter, Algorithm 1 line 3) marks a solid blob; a compact
    // component without one must make up for it with twice the minimum (weighted) area below.
    const bool has_core = !options_.median_filter || c.core;

    // Sub-pixel centroid. Interior pixels (the component eroded by one) weigh 1 (kContrast) or
    // their score (kPredicate); rim pixels, out to two pixels beyond the component (anti-aliasing
    // and optical blur), weigh by how much marker colour they hold.
    const int rim = 2;
    const int bx0 = std::max(0, win.x + c.x0 - rim), by0 = std::max(0, win.y + c.y0 - rim);
    const int bx1 = std::min(bgr.cols - 1, win.x + c.x1 + rim), by1 = std::min(bgr.rows - 1, win.y + c.y1 + rim);
    auto interior = [&](int ix, int iy) -> bool {
      const int x = ix - win.x, y = iy - win.y;
      return x >= 0 && y >= 0 && x < w && y < h && eroded_[static_cast<size_t>(y) * w + x];
    };
    double score_sum = 0;
    for (int y = c.y0; y <= c.y1; ++y) {
      const size_t o = static_cast<size_t>(y) * w;
      for (int x = c.x0; x <= c.x1; ++x) score_sum += binary_[o + x] ? score_[o + x] : 0;
    }

    bool contrast = options_.weighting == CentroidWeighting::kContrast;
    Eigen::Vector3d bg(0, 0, 0), fg(0, 0, 0);
    Eigen::Matrix3d bg_plane = Eigen::Matrix3d::Zero();  // rows: b0, bx, by; columns: B, G, R
    double bg_cx = 0, bg_cy = 0;
    if (contrast) {
      // Local background: a plane per channel, b(x, y) = b0 + bx (x - cx) + by (y - cy), fitted to
      // the ring just outside the weighted box (predicate-rejected pixels only), so shading
      // across the sticker does not pull the rim weights one way.
      const int rx0 = bx0 - 1, ry0 = by0 - 1, rx1 = bx1 + 1, ry1 = by1 + 1;
      const double cx = 0.5 * (rx0 + rx1), cy = 0.5 * (ry0 + ry1);
      // Two passes: the second drops ring pixels far from the first plane (a dark crease, the
      // edge of the face, a neighbouring sticker's rim), so they do not tilt the plane.
      // The ring's pixels (border of the box, inside the image, rejected by the predicate).
      ring_.clear();
      auto add = [&](int ix, int iy) {
        if (ix < 0 || iy < 0 || ix >= bgr.cols || iy >= bgr.rows) return;
        const uint8_t* p = bgr.ptr<uint8_t>(iy) + 3 * ix;
        if (!lut[ColourPredicate::LutIndex(p[0], p[1], p[2])])
          ring_.push_back({static_cast<float>(ix - cx), static_cast<float>(iy - cy), p[0], p[1], p[2]});
      };
      for (int ix = rx0; ix <= rx1; ++ix) add(ix, ry0), add(ix, ry1);
      for (int iy = ry0 + 1; iy < ry1; ++iy) add(rx0, iy), add(rx1, iy);
      int nb = 0;
      for (int pass = 0; pass < 2; ++pass) {
        // Normal equations of [1 x y] b = colour, accumulated in scalars.
        double s1 = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0, sc[3] = {0, 0, 0}, sxc[3] = {0, 0, 0},
               syc[3] = {0, 0, 0};
        const Eigen::Matrix3d previous = bg_plane;
        nb = 0;
        for (const RingPixel& r : ring_) {
          if (pass == 1) {
            double e2 = 0;
            for (int k = 0; k < 3; ++k) {
              const double e = r.c[k] - (previous(0, k) + previous(1, k) * r.x + previous(2, k) * r.y);
              e2 += e * e;
            }
            if (e2 > 400.0) continue;  // 20 grey levels from the first plane
          }
          s1 += 1, sx += r.x, sy += r.y, sxx += r.x * r.x, sxy += r.x * r.y, syy += r.y * r.y;
          for (int k = 0; k < 3; ++k) sc[k] += r.c[k], sxc[k] += r.x * r.c[k], syc[k] += r.y * r.c[k];
          ++nb;
        }
        if (nb == 0) break;
        Eigen::Matrix3d A;
        A << s1, sx, sy, sx, sxx, sxy, sy, sxy, syy;
        Eigen::Matrix3d B;
        for (int k = 0; k < 3; ++k) B(0, k) = sc[k], B(1, k) = sxc[k], B(2, k) = syc[k];
        if (nb >= 8 && std::abs(A.determinant()) > 1e-6) {
          bg_plane = A.inverse() * B;
        } else {
          bg_plane.setZero();
          for (int k = 0; k < 3; ++k) bg_plane(0, k) = sc[k] / s1;
        }
      }
      bg_cx = cx;
      bg_cy = cy;
      bg = bg_plane.row(0).transpose();
      int nf = 0;
      for (int pass = 0; pass < 2 && nf == 0; ++pass) {
        const std::vector<uint8_t>& mask = pass == 0 ? eroded_ : binary_;
        double f0 = 0, f1 = 0, f2 = 0;
        for (int y = c.y0; y <= c.y1; ++y) {
          const uint8_t* mrow = &mask[static_cast<size_t>(y) * w];
          const uint8_t* p = bgr.ptr<uint8_t>(win.y + y) + 3 * win.x;
          for (int x = c.x0; x <= c.x1; ++x)
            if (mrow[x]) f0 += p[3 * x], f1 += p[3 * x + 1], f2 += p[3 * x + 2], ++nf;
        }
        fg = Eigen::Vector3d(f0, f1, f2);
      }
      if (nb < 4 || nf == 0) {
        contrast = false;
      } else {
        fg /= nf;
        if ((fg - bg).squaredNorm() < 100) contrast = false;  // too little contrast to weigh by
      }
    }
    const Eigen::Vector3d d = fg - bg;
    const double d2 = d.squaredNorm();
    const double inv_d2 = contrast ? 1.0 / d2 : 0.0;
    const double max_mix_residual = 12.0 + 0.2 * std::sqrt(d2);
    const double max_e2 = max_mix_residual * max_mix_residual;
    double sw = 0, swx = 0, swy = 0, swxx = 0, swyy = 0, swxy = 0;
    for (int iy = by0; iy <= by1; ++iy) {
      const int y = iy - win.y;
      if (y < 0 || y >= h) continue;
      const uint8_t* dil = &dilated_[static_cast<size_t>(y) * w];
      const uint8_t* row = bgr.ptr<uint8_t>(iy);
      // Background plane along this row: bg(ix) = row_bg + ix * step_bg.
      double row_bg[3], step_bg[3];
      for (int k = 0; k < 3; ++k) {
        step_bg[k] = bg_plane(1, k);
        row_bg[k] = bg_plane(0, k) - bg_plane(1, k) * bg_cx + bg_plane(2, k) * (iy - bg_cy);
      }
      for (int ix = bx0; ix <= bx1; ++ix) {
        const int x = ix - win.x;
        if (x < 0 || x >= w || !dil[x]) continue;
        const uint8_t* p = row + 3 * ix;
        double wgt;
        if (contrast) {
          if (interior(ix, iy)) {
            wgt = 1.0;
          } else {
            // c = bg + a d + e: a mix of marker and background has a small e; a dark crease, a
            // shadow or hair next to the sticker does not, and weighs nothing.
            const double c0 = p[0] - (row_bg[0] + step_bg[0] * ix);
            const double c1 = p[1] - (row_bg[1] + step_bg[1] * ix);
            const double c2 = p[2] - (row_bg[2] + step_bg[2] * ix);
            const double dot = c0 * d[0] + c1 * d[1] + c2 * d[2];
            const double a = dot * inv_d2;
            const double e2 = c0 * c0 + c1 * c1 + c2 * c2 - a * dot;
            wgt = (a < 0.05 || e2 > max_e2) ? 0.0 : std::min(1.0, a);
          }
        } else {
          wgt = lut[ColourPredicate::LutIndex(p[0], p[1], p[2])] / 255.0;
        }
        if (wgt == 0.0) continue;
        sw += wgt;
        swx += wgt * ix;
        swy += wgt * iy;
        swxx += wgt * ix * ix;
        swyy += wgt * iy * iy;
        swxy += wgt * ix * iy;
      }
    }
    if (sw <= 0) continue;
    // Gating on the weighted area and shape (second moments with a pixel's own 1/12 px^2).
    const double area = sw;
    if (area > options_.max_area_px) continue;
    const double mx = swx / sw, my = swy / sw;
    const double cxx = swxx / sw - mx * mx + 1.0 / 12, cyy = swyy / sw - my * my + 1.0 / 12;
    const double cxy = swxy / sw - mx * my;
    const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
    const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
    const double l1 = tr / 2 + disc, l2 = std::max(1e-6, tr / 2 - disc);
    const double elongation = std::sqrt(l1 / l2);
    const double fill = area / (4 * M_PI * std::sqrt(l1 * l2));
    // A component with no median core is thinner than 2 px or smaller than 2x3 px: a speck when
    // it is compact, a sticker seen edge-on when it is a short line (a disc tilted by theta is an
    // ellipse of elongation 1/cos(theta); the synthetic subject's eye_outer_r at ~80 deg is one
    // predicate-positive column, weighted area 9-10 px). Compact core-less blobs need twice the area.
    const bool speck_like = !has_core && elongation < options_.min_coreless_elongation;
    if (area < (speck_like ? 2.0 : 1.0) * options_.min_area_px) continue;
    if (elongation > options_.max_elongation || fill < options_.min_fill) continue;
    MarkerCandidate m;
    m.centre_px = Eigen::Vector2d(swx / sw, swy / sw);
    m.area_px = area;
    m.elongation = elongation;
    m.fill = fill;
    m.mean_score = score_sum / c.n;
    m.box = cv::Rect(win.x + c.x0, win.y + c.y0, c.x1 - c.x0 + 1, c.y1 - c.y0 + 1);
    out->push_back(m);
  }
}

std::vector<MarkerCandidate> DetectMarkers(const cv::Mat& bgr, const ColourPredicate& predicate,
                                           const DetectionOptions& options) {
  MarkerDetector detector(options);
  return detector.Detect(bgr, predicate);
}

}  // namespace facecap
