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
  std::vector<int> runs;
};

void DetectionOptions::Check() const {
  if (search_step < 1 || search_step > 4) throw Error("detection: search_step must be 1..4");
  if (!(min_area_px >= 1 && max_area_px > min_area_px))
    throw Error("detection: need 1 <= min_area_px < max_area_px");
  if (!(max_elongation >= 1)) throw Error("detection: max_elongation must be >= 1");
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

std::vector<MarkerCandidate> MarkerDetector::Detect(const cv::Mat& bgr,
                                                    const ColourPredicate& predicate) {
  CheckInputs(bgr, predicate);
  const uint8_t* lut = predicate.Lut();
  const int s = options_.search_step;
  const int cw = (bgr.cols + s - 1) / s, ch = (bgr.rows + s - 1) / s;
  coarse_row_.resize(static_cast<size_t>(cw) * ch);
  // Coarse mask: the packed-pixel table on every s-th pixel of every s-th row.
  for (int cy = 0; cy < ch; ++cy) {
    const uint8_t* p = bgr.ptr<uint8_t>(cy * s);
    uint8_t* m = coarse_row_.data() + static_cast<size_t>(cy) * cw;
    const int step = 3 * s;
    for (int cx = 0; cx < cw; ++cx, p += step) m[cx] = lut[ColourPredicate::LutIndex(p[0], p[1], p[2])];
  }
  std::vector<Run> runs;
  const int n = LabelRuns(coarse_row_.data(), cw, ch, &runs, &parent_);
  std::vector<cv::Rect> windows;
  if (n > 0) {
    std::vector<int> x0(n, 1 << 30), y0(n, 1 << 30), x1(n, -1), y1(n, -1), count(n, 0);
    for (const Run& r : runs) {
      x0[r.label] = std::min(x0[r.label], r.x0);
      x1[r.label] = std::max(x1[r.label], r.x1);
      y0[r.label] = std::min(y0[r.label], r.y);
      y1[r.label] = std::max(y1[r.label], r.y);
      count[r.label] += r.x1 - r.x0 + 1;
    }
    const cv::Rect image(0, 0, bgr.cols, bgr.rows);
    const int pad = s + options_.window_margin_px;
    for (int i = 0; i < n; ++i) {
      const double area_estimate = static_cast<double>(count[i]) * s * s;
      // A speck one coarse pixel wide may still be a real marker when s is 1; the fine stage gates.
      if (area_estimate < 0.3 * options_.min_area_px) continue;
      if (area_estimate > 3.0 * options_.max_area_px) continue;
      cv::Rect w(x0[i] * s - pad, y0[i] * s - pad, (x1[i] - x0[i] + 1) * s + 2 * pad,
                 (y1[i] - y0[i] + 1) * s + 2 * pad);
      w &= image;
      if (w.area() > 0) windows.push_back(w);
    }
  }
  MergeOverlapping(&windows);
  std::vector<MarkerCandidate> out;
  for (const cv::Rect& w : windows) DetectInWindow(bgr, lut, w, true, &out);
  return out;
}

std::vector<MarkerCandidate> MarkerDetector::DetectInRegions(const cv::Mat& bgr,
                                                             const ColourPredicate& predicate,
                                                             const std::vector<cv::Rect>& regions) {
  CheckInputs(bgr, predicate);
  const cv::Rect image(0, 0, bgr.cols, bgr.rows);
  std::vector<cv::Rect> windows;
  for (const cv::Rect& r : regions) {
    const cv::Rect w = r & image;
    if (w.width >= 3 && w.height >= 3) windows.push_back(w);
  }
  MergeOverlapping(&windows);
  std::vector<MarkerCandidate> out;
  for (const cv::Rect& w : windows) DetectInWindow(bgr, predicate.Lut(), w, true, &out);
  return out;
}

void MarkerDetector::DetectInWindow(const cv::Mat& bgr, const uint8_t* lut, const cv::Rect& win,
                                    bool regrow, std::vector<MarkerCandidate>* out) {
  const int w = win.width, h = win.height;
  const size_t size = static_cast<size_t>(w) * h;
  score_.resize(size);
  binary_.resize(size);
  filtered_.resize(size);
  for (int y = 0; y < h; ++y) {
    const uint8_t* p = bgr.ptr<uint8_t>(win.y + y) + 3 * win.x;
    uint8_t* sc = score_.data() + static_cast<size_t>(y) * w;
    uint8_t* b = binary_.data() + static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x, p += 3) {
      sc[x] = lut[ColourPredicate::LutIndex(p[0], p[1], p[2])];
      b[x] = sc[x] != 0;
    }
  }
  if (options_.median_filter) {
    // 3x3 median of a binary mask = majority (>= 5 of 9); outside the window counts as 0.
    for (int y = 0; y < h; ++y) {
      const uint8_t* up = y > 0 ? &binary_[(y - 1) * static_cast<size_t>(w)] : nullptr;
      const uint8_t* mid = &binary_[y * static_cast<size_t>(w)];
      const uint8_t* dn = y + 1 < h ? &binary_[(y + 1) * static_cast<size_t>(w)] : nullptr;
      uint8_t* f = &filtered_[y * static_cast<size_t>(w)];
      auto col = [&](int x) -> int {
        if (x < 0 || x >= w) return 0;
        return (up ? up[x] : 0) + mid[x] + (dn ? dn[x] : 0);
      };
      int a = col(-1), b = col(0);
      for (int x = 0; x < w; ++x) {
        const int c = col(x + 1);
        f[x] = (a + b + c) >= 5;
        a = b;
        b = c;
      }
    }
  } else {
    filtered_ = binary_;
  }

  std::vector<Run> runs;
  // Components of the raw mask; the median-filtered mask decides which of them are specks.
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
    c.runs.push_back(static_cast<int>(i));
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
          u.runs.insert(u.runs.end(), b.runs.begin(), b.runs.end());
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
      std::vector<uint8_t> keep_score = score_, keep_bin = binary_, keep_f = filtered_;
      std::vector<int> keep_parent = parent_;
      DetectInWindow(bgr, lut, bigger, false, &again);
      score_.swap(keep_score); binary_.swap(keep_bin); filtered_.swap(keep_f); parent_.swap(keep_parent);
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
    // A 3x3-majority core (the median filter, Algorithm 1 line 3) marks a solid blob; without one
    // the component must make up for it with twice the minimum (weighted) area below.
    bool has_core = !options_.median_filter;
    for (int ri : c.runs) {
      const Run& r = runs[ri];
      for (int x = r.x0; x <= r.x1 && !has_core; ++x) has_core = filtered_[static_cast<size_t>(r.y) * w + x] != 0;
      if (has_core) break;
    }

    // Sub-pixel centroid. Interior pixels (the component eroded by one) weigh 1 (kContrast) or
    // their score (kPredicate); rim pixels, out to two pixels beyond the component (anti-aliasing
    // and optical blur), weigh by how much marker colour they hold.
    const int rim = 2;
    const int bx0 = std::max(0, win.x + c.x0 - rim), by0 = std::max(0, win.y + c.y0 - rim);
    const int bx1 = std::min(bgr.cols - 1, win.x + c.x1 + rim), by1 = std::min(bgr.rows - 1, win.y + c.y1 + rim);
    auto in_filtered = [&](int ix, int iy) -> bool {  // image coordinates
      const int x = ix - win.x, y = iy - win.y;
      return x >= 0 && y >= 0 && x < w && y < h && binary_[static_cast<size_t>(y) * w + x];
    };
    auto near_component = [&](int ix, int iy) {  // within `rim` pixels (Chebyshev) of the component
      for (int dy = -rim; dy <= rim; ++dy)
        for (int dx = -rim; dx <= rim; ++dx)
          if (in_filtered(ix + dx, iy + dy)) return true;
      return false;
    };
    auto interior = [&](int ix, int iy) {
      return in_filtered(ix, iy) && in_filtered(ix - 1, iy) && in_filtered(ix + 1, iy) &&
             in_filtered(ix, iy - 1) && in_filtered(ix, iy + 1);
    };
    double score_sum = 0;
    for (int iy = win.y + c.y0; iy <= win.y + c.y1; ++iy)
      for (int ix = win.x + c.x0; ix <= win.x + c.x1; ++ix)
        if (in_filtered(ix, iy)) {
          const uint8_t* p = bgr.ptr<uint8_t>(iy) + 3 * ix;
          score_sum += lut[ColourPredicate::LutIndex(p[0], p[1], p[2])];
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
      int nb = 0;
      for (int pass = 0; pass < 2; ++pass) {
        Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
        Eigen::Matrix3d B = Eigen::Matrix3d::Zero();  // columns: channels
        const Eigen::Matrix3d previous = bg_plane;
        nb = 0;
        for (int iy = ry0; iy <= ry1; ++iy)
          for (int ix = rx0; ix <= rx1; ++ix) {
            if (iy != ry0 && iy != ry1 && ix != rx0 && ix != rx1) continue;
            if (ix < 0 || iy < 0 || ix >= bgr.cols || iy >= bgr.rows) continue;
            const uint8_t* p = bgr.ptr<uint8_t>(iy) + 3 * ix;
            if (lut[ColourPredicate::LutIndex(p[0], p[1], p[2])]) continue;
            const Eigen::Vector3d basis(1.0, ix - cx, iy - cy);
            const Eigen::RowVector3d colour(p[0], p[1], p[2]);
            if (pass == 1 && (colour - basis.transpose() * previous).norm() > 20.0) continue;
            A += basis * basis.transpose();
            B += basis * colour;
            ++nb;
          }
        if (nb >= 8 && std::abs(A.determinant()) > 1e-6) bg_plane = A.ldlt().solve(B);
        else if (nb > 0) bg_plane.setZero(), bg_plane.row(0) = B.row(0) / A(0, 0);
        else break;
      }
      bg_cx = cx;
      bg_cy = cy;
      bg = bg_plane.row(0).transpose();
      int nf = 0;
      for (int pass = 0; pass < 2 && nf == 0; ++pass)
        for (int iy = win.y + c.y0; iy <= win.y + c.y1; ++iy)
          for (int ix = win.x + c.x0; ix <= win.x + c.x1; ++ix) {
            if (!(pass == 0 ? interior(ix, iy) : in_filtered(ix, iy))) continue;
            const uint8_t* p = bgr.ptr<uint8_t>(iy) + 3 * ix;
            fg += Eigen::Vector3d(p[0], p[1], p[2]);
            ++nf;
          }
      if (nb < 4 || nf == 0) {
        contrast = false;
      } else {
        fg /= nf;
        if ((fg - bg).squaredNorm() < 100) contrast = false;  // too little contrast to weigh by
      }
    }
    const Eigen::Vector3d d = fg - bg;
    const double inv_d2 = contrast ? 1.0 / d.squaredNorm() : 0.0;
    const double max_mix_residual = 12.0 + 0.2 * d.norm();
    double sw = 0, swx = 0, swy = 0, swxx = 0, swyy = 0, swxy = 0;
    for (int iy = by0; iy <= by1; ++iy)
      for (int ix = bx0; ix <= bx1; ++ix) {
        if (!near_component(ix, iy)) continue;
        const uint8_t* p = bgr.ptr<uint8_t>(iy) + 3 * ix;
        double wgt;
        if (contrast) {
          if (interior(ix, iy)) {
            wgt = 1.0;
          } else {
            // c = bg + a d + e: a mix of marker and background has a small e; a dark crease, a
            // shadow or hair next to the sticker does not, and weighs nothing.
            const Eigen::Vector3d bg_here = (Eigen::RowVector3d(1.0, ix - bg_cx, iy - bg_cy) * bg_plane).transpose();
            const Eigen::Vector3d cb = Eigen::Vector3d(p[0], p[1], p[2]) - bg_here;
            const double a = cb.dot(d) * inv_d2;
            const double e = (cb - a * d).norm();
            wgt = (a < 0.05 || e > max_mix_residual) ? 0.0 : std::min(1.0, a);
          }
        } else {
          wgt = lut[ColourPredicate::LutIndex(p[0], p[1], p[2])] / 255.0;
        }
        sw += wgt;
        swx += wgt * ix;
        swy += wgt * iy;
        swxx += wgt * ix * ix;
        swyy += wgt * iy * iy;
        swxy += wgt * ix * iy;
      }
    if (sw <= 0) continue;
    // Gating on the weighted area and shape (second moments with a pixel's own 1/12 px^2).
    const double area = sw;
    if (area < (has_core ? 1.0 : 2.0) * options_.min_area_px || area > options_.max_area_px) continue;
    const double mx = swx / sw, my = swy / sw;
    const double cxx = swxx / sw - mx * mx + 1.0 / 12, cyy = swyy / sw - my * my + 1.0 / 12;
    const double cxy = swxy / sw - mx * my;
    const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
    const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
    const double l1 = tr / 2 + disc, l2 = std::max(1e-6, tr / 2 - disc);
    const double elongation = std::sqrt(l1 / l2);
    const double fill = area / (4 * M_PI * std::sqrt(l1 * l2));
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
