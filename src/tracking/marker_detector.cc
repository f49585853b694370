#include "facecap/tracking/marker_detector.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <optional>

#include "facecap/core/error.h"

namespace facecap {
namespace {

int FloorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
int CeilDiv(int a, int b) { return -FloorDiv(-a, b); }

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

bool BoxesWithin(const cv::Rect& a, const cv::Rect& b, double gap) {
  const double dx = std::max({0, a.x - (b.x + b.width - 1), b.x - (a.x + a.width - 1)});
  const double dy = std::max({0, a.y - (b.y + b.height - 1), b.y - (a.y + a.height - 1)});
  return std::hypot(std::max(0.0, dx - 1), std::max(0.0, dy - 1)) <= gap;
}

// Merges overlapping rectangles until none overlap.
void MergeOverlapping(std::vector<cv::Rect>* rects) {
  std::vector<cv::Rect>& r = *rects;
  bool changed = true;
  while (changed) {
    changed = false;
    for (size_t i = 0; i < r.size(); ++i)
      for (size_t j = i + 1; j < r.size();) {
        if ((r[i] & r[j]).area() > 0) {
          r[i] |= r[j];
          r[j] = r.back();
          r.pop_back();
          changed = true;
        } else {
          ++j;
        }
      }
  }
}

// ColourPredicate::LutIndex of the BGR pixel at p, from one unaligned 32-bit load (p[3] must be readable).
inline int PackedIndex(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  if constexpr (__BYTE_ORDER__ == __ORDER_BIG_ENDIAN__) v = __builtin_bswap32(v);
  return static_cast<int>(((v << 7) & 0x7C00u) | ((v >> 6) & 0x03E0u) | ((v >> 19) & 0x001Fu));
}

inline bool Bit(const uint64_t* row, int x) { return (row[x >> 6] >> (x & 63)) & 1; }

// Row r shifted by `k` pixels towards +x (k > 0) or -x (k < 0), word by word, zeros shifted in.
inline uint64_t ShiftedWord(const uint64_t* row, int words, int i, int k) {
  if (k == 0) return row[i];
  if (k > 0) {
    const uint64_t lo = i > 0 ? row[i - 1] >> (64 - k) : 0;
    return (row[i] << k) | lo;
  }
  const uint64_t hi = i + 1 < words ? row[i + 1] << (64 + k) : 0;
  return (row[i] >> -k) | hi;
}

// Predicate mask bits (rows of (w + 63) / 64 words) of `win` in `bgr`: one table load per pixel,
// read as a 32-bit word except the image's very last pixel.
void PredicateMask(const cv::Mat& bgr, const uint8_t* __restrict lut, const cv::Rect& win, uint64_t* __restrict bits) {
  const int w = win.width, h = win.height, words = (w + 63) / 64;
  for (int y = 0; y < h; ++y) {
    const uint8_t* __restrict p = bgr.ptr<uint8_t>(win.y + y) + 3 * win.x;
    uint64_t* __restrict b = bits + static_cast<size_t>(y) * words;
    const bool last_row = win.y + y == bgr.rows - 1 && win.x + w == bgr.cols;
    const int safe_w = last_row ? w - 1 : w;
    for (int x0 = 0; x0 < w; x0 += 64) {
      const int n = std::min(64, safe_w - x0);
      uint64_t word = 0;
      for (int i = 0; i < n; ++i, p += 3) word |= static_cast<uint64_t>(lut[PackedIndex(p)] != 0) << i;
      b[x0 >> 6] = word;
    }
    if (last_row)
      b[(w - 1) >> 6] |= static_cast<uint64_t>(lut[ColourPredicate::LutIndex(p[0], p[1], p[2])] != 0) << ((w - 1) & 63);
  }
}

}  // namespace

// Row runs of set bits (8-connected components by union-find over overlapping runs of
// consecutive rows). Labels are resolved to compact roots 0..n-1; returns n.
int MarkerDetector::LabelBitRuns(const uint64_t* bits, int words, int h, std::vector<Run>* runs,
                                 std::vector<int>* parent, std::vector<int>* compact) {
  runs->clear();
  parent->clear();
  size_t prev_begin = 0, prev_end = 0;
  for (int y = 0; y < h; ++y) {
    const uint64_t* row = bits + static_cast<size_t>(y) * words;
    const size_t cur_begin = runs->size();
    bool open = false;
    int start = 0;
    for (int i = 0; i < words; ++i) {
      const uint64_t v = row[i];
      if (!open && v == 0) continue;
      if (open && v == ~uint64_t{0}) continue;
      int pos = 0;
      while (pos < 64) {
        if (!open) {
          const uint64_t rest = v >> pos;
          if (!rest) break;
          pos += __builtin_ctzll(rest);
          start = 64 * i + pos;
          open = true;
        } else {
          const uint64_t rest = ~v >> pos;
          if (!rest) break;
          pos += __builtin_ctzll(rest);
          const int label = static_cast<int>(parent->size());
          parent->push_back(label);
          runs->push_back({y, start, 64 * i + pos - 1, label});
          open = false;
        }
      }
    }
    if (open) {
      const int label = static_cast<int>(parent->size());
      parent->push_back(label);
      runs->push_back({y, start, 64 * words - 1, label});
    }
    const size_t cur_end = runs->size();
    // Join with overlapping runs of the previous row (8-connected: touching diagonally counts).
    size_t p = prev_begin;
    for (size_t c = cur_begin; c < cur_end; ++c) {
      Run& cr = (*runs)[c];
      while (p < prev_end && (*runs)[p].x1 < cr.x0 - 1) ++p;
      for (size_t q = p; q < prev_end && (*runs)[q].x0 <= cr.x1 + 1; ++q) Unite(*parent, cr.label, (*runs)[q].label);
    }
    prev_begin = cur_begin;
    prev_end = cur_end;
  }
  compact->assign(parent->size(), -1);
  int n = 0;
  for (Run& r : *runs) {
    const int root = Find(*parent, r.label);
    if ((*compact)[root] < 0) (*compact)[root] = n++;
    r.label = (*compact)[root];
  }
  return n;
}

void DetectionOptions::Check() const {
  if (search_step < 1 || search_step > 4) throw Error("detection: search_step must be 1..4");
  if (region_step < 1 || region_step > 4) throw Error("detection: region_step must be 1..4");
  if (region_dense_half_px < 0 || region_dense_half_px > 64)
    throw Error("detection: region_dense_half_px must be 0..64");
  if (!(min_area_px >= 1 && max_area_px > min_area_px)) throw Error("detection: need 1 <= min_area_px < max_area_px");
  if (!(max_elongation >= 1)) throw Error("detection: max_elongation must be >= 1");
  if (!(min_coreless_elongation >= 1)) throw Error("detection: min_coreless_elongation must be >= 1");
  if (!(min_fill >= 0 && min_fill <= 1)) throw Error("detection: min_fill must be in [0, 1]");
  if (!(merge_distance_px >= 0)) throw Error("detection: merge_distance_px must be >= 0");
  if (!(merge_max_elongation >= 1)) throw Error("detection: merge_max_elongation must be >= 1");
  if (window_margin_px < 1 || window_margin_px > 32) throw Error("detection: window_margin_px must be 1..32");
  if (!(shade_residual >= 0)) throw Error("detection: shade_residual must be >= 0");
  if (min_shaded_ring_px < 1) throw Error("detection: min_shaded_ring_px must be >= 1");
  if (!(min_shade > 0 && min_shade <= 1 && max_shade >= 1))
    throw Error("detection: need 0 < min_shade <= 1 <= max_shade");
}

MarkerDetector::MarkerDetector(DetectionOptions options) : options_(options) { options_.Check(); }

static void CheckInputs(const cv::Mat& bgr, const ColourPredicate& predicate) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw Error("marker detection: the image must be a non-empty 8-bit BGR image");
  if (!predicate.IsTrained()) throw Error("marker detection: the colour predicate is not trained");
}

void MarkerDetector::CoarseWindows(const cv::Mat& bgr, const uint8_t* lut, const std::vector<cv::Rect>& areas, int s,
                                   bool tall, const std::vector<cv::Rect>& searched, std::vector<cv::Rect>* windows) {
  // The search lattice, anchored at the image origin so overlapping areas share its points: rows
  // y = rs * cy, columns x = cs * k + offset(cy), odd lattice rows shifted by half a column step.
  // Both patterns test 1/(2 s^2) of the pixels: the brick (rs = s, cs = 2s) holds a point in every
  // s x 2s and 2s x s rectangle (thin markers of either orientation); the tall one (rs = 2s, cs = s)
  // in every s x 2s rectangle (at s = 2 also every 1 x 8 column) but reads only every 2s-th row
  // of the image (the regions, where each prediction is also searched densely). s = 1 is every
  // pixel. A point shared by overlapping areas sets the same bit twice.
  const int rs = s == 1 || !tall ? s : 2 * s;
  const int cs = s == 1 ? 1 : tall ? s : 2 * s;
  const int shift = s == 1 ? 0 : tall ? s / 2 : s;
  auto offset = [&](int cy) { return (cy & 1) * shift; };
  int gx0 = 1 << 30, gy0 = 1 << 30, gx1 = -1, gy1 = -1;
  for (const cv::Rect& r : areas) {
    gx0 = std::min(gx0, r.x);
    gy0 = std::min(gy0, r.y);
    gx1 = std::max(gx1, r.x + r.width - 1);
    gy1 = std::max(gy1, r.y + r.height - 1);
  }
  const int k0 = std::max(0, FloorDiv(gx0 - shift, cs)), k1 = FloorDiv(gx1, cs);
  const int cy0 = CeilDiv(gy0, rs), cy1 = FloorDiv(gy1, rs);
  if (k1 < k0 || cy1 < cy0) return;
  const int cw = k1 - k0 + 1, ch = cy1 - cy0 + 1;
  const int words = (cw + 63) / 64;
  coarse_bits_.assign(static_cast<size_t>(words) * ch, 0);
  const size_t pixel_step = 3 * static_cast<size_t>(cs);
  // Lattice row by lattice row, the column ranges of the areas crossing it, sorted and merged: the
  // search windows of neighbouring markers overlap, and a point they share is read once. (Each bit
  // is its pixel's table value, so setting it once is what setting it from every area did.)
  for (int cy = cy0; cy <= cy1; ++cy) {
    const int o = offset(cy);
    spans_.clear();
    for (const cv::Rect& r : areas) {
      const int ry0 = CeilDiv(r.y, rs), ry1 = FloorDiv(r.y + r.height - 1, rs);
      if (cy < ry0 || cy > ry1) continue;
      const int a0 = CeilDiv(r.x - o, cs), a1 = FloorDiv(r.x + r.width - 1 - o, cs);
      if (a1 >= a0) spans_.emplace_back(a0, a1);
    }
    std::sort(spans_.begin(), spans_.end());
    size_t merged = 0;
    for (size_t k = 1; k < spans_.size(); ++k) {
      if (spans_[k].first <= spans_[merged].second + 1)
        spans_[merged].second = std::max(spans_[merged].second, spans_[k].second);
      else
        spans_[++merged] = spans_[k];
    }
    if (!spans_.empty()) spans_.resize(merged + 1);
    for (const auto& [a0, a1] : spans_) {
      const uint8_t* p = bgr.ptr<uint8_t>(cy * rs) + 3 * (static_cast<size_t>(a0) * cs + o);
      uint64_t* row = coarse_bits_.data() + static_cast<size_t>(cy - cy0) * words;
      // One packed-pixel table load per lattice point (the pixel read as one 32-bit word; not the
      // image's very last pixel, whose fourth byte may lie beyond the buffer); bits gathered a
      // word at a time.
      int k = a0 - k0;
      int kend = a1 - k0;
      const bool last_pixel = cy * rs == bgr.rows - 1 && a1 * cs + o == bgr.cols - 1;
      if (last_pixel) {
        const uint8_t* q = bgr.ptr<uint8_t>(bgr.rows - 1) + 3 * (bgr.cols - 1);
        if (lut[ColourPredicate::LutIndex(q[0], q[1], q[2])]) row[kend >> 6] |= uint64_t{1} << (kend & 63);
        --kend;
      }
      while (k <= kend) {
        const int wi = k >> 6;
        const int stop = std::min(kend, 64 * wi + 63);
        uint64_t word = 0;
        for (; k <= stop; ++k, p += pixel_step) word |= static_cast<uint64_t>(lut[PackedIndex(p)] != 0) << (k & 63);
        row[wi] |= word;
      }
    }
  }
  const int n = LabelBitRuns(coarse_bits_.data(), words, ch, &runs_, &parent_, &compact_);
  if (n == 0) return;
  bounds_.assign(5 * static_cast<size_t>(n), 0);
  for (int i = 0; i < n; ++i)
    bounds_[5 * i] = 1 << 30, bounds_[5 * i + 1] = 1 << 30, bounds_[5 * i + 2] = -1, bounds_[5 * i + 3] = -1;
  for (const Run& r : runs_) {
    int* b = &bounds_[5 * static_cast<size_t>(r.label)];
    b[0] = std::min(b[0], r.x0);
    b[1] = std::min(b[1], r.y);
    b[2] = std::max(b[2], r.x1);
    b[3] = std::max(b[3], r.y);
    b[4] += r.x1 - r.x0 + 1;
  }
  const cv::Rect image(0, 0, bgr.cols, bgr.rows);
  // A window holds the lattice cells around its points: one column spacing and one row spacing
  // beyond them, plus the margin.
  const int pad_x = cs + options_.window_margin_px, pad_y = rs + options_.window_margin_px;
  for (int i = 0; i < n; ++i) {
    const int* b = &bounds_[5 * static_cast<size_t>(i)];
    const double area_estimate = static_cast<double>(b[4]) * rs * cs;
    // No lower bound: one predicate-positive pixel may be a sticker seen edge-on whose rim (a
    // marker/skin mix the predicate rejects) carries most of its weighted area; the fine stage gates.
    if (area_estimate > 3.0 * options_.max_area_px) continue;
    const cv::Rect points((b[0] + k0) * cs, (b[1] + cy0) * rs, (b[2] - b[0]) * cs + shift + 1, (b[3] - b[1]) * rs + 1);
    // Lattice points all inside a densely searched area: its window already holds them.
    bool seen = false;
    for (const cv::Rect& d : searched) seen |= (points & d) == points;
    if (seen) continue;
    const cv::Rect w =
        cv::Rect(points.x - pad_x, points.y - pad_y, points.width + 2 * pad_x, points.height + 2 * pad_y) & image;
    if (w.area() > 0) windows->push_back(w);
  }
}

void MarkerDetector::DenseWindows(const cv::Mat& bgr, const uint8_t* lut, const std::vector<cv::Rect>& cores,
                                  std::vector<cv::Rect>* windows, std::vector<cv::Rect>* searched) {
  searched->clear();
  const cv::Rect image(0, 0, bgr.cols, bgr.rows);
  const int pad = options_.window_margin_px + 1;
  for (const cv::Rect& c : cores) {
    // The box of the predicate-positive pixels of c. Each row's pixels are gathered into 64-bit
    // words without a branch per pixel (one table load each, as PredicateMask); the row's first and
    // last positive pixel are then the words' lowest and highest set bits: the same box as testing
    // pixel by pixel.
    int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
    for (int y = c.y; y < c.y + c.height; ++y) {
      const uint8_t* p = bgr.ptr<uint8_t>(y) + 3 * c.x;
      const bool last_row = y == bgr.rows - 1;  // its last pixel's fourth byte may lie beyond the buffer
      for (int xw = c.x; xw < c.x + c.width; xw += 64) {
        const int n = std::min(64, c.x + c.width - xw);
        uint64_t word = 0;
        if (last_row) {
          for (int i = 0; i < n; ++i, p += 3)
            word |= static_cast<uint64_t>(lut[ColourPredicate::LutIndex(p[0], p[1], p[2])] != 0) << i;
        } else {
          for (int i = 0; i < n; ++i, p += 3) word |= static_cast<uint64_t>(lut[PackedIndex(p)] != 0) << i;
        }
        if (word == 0) continue;
        x0 = std::min(x0, xw + __builtin_ctzll(word));
        x1 = std::max(x1, xw + 63 - __builtin_clzll(word));
        y0 = std::min(y0, y);
        y1 = y;
      }
    }
    searched->push_back(c);  // every positive pixel of c lies in the window below (or there are none)
    if (x1 < 0) continue;
    const cv::Rect w = cv::Rect(x0 - pad, y0 - pad, x1 - x0 + 1 + 2 * pad, y1 - y0 + 1 + 2 * pad) & image;
    if (w.area() > 0) windows->push_back(w);
  }
}

std::vector<MarkerCandidate> MarkerDetector::Detect(const cv::Mat& bgr, const ColourPredicate& predicate) {
  CheckInputs(bgr, predicate);
  windows_.clear();
  CoarseWindows(bgr, predicate.Lut(), {cv::Rect(0, 0, bgr.cols, bgr.rows)}, options_.search_step, false, {}, &windows_);
  MergeOverlapping(&windows_);
  std::vector<MarkerCandidate> out;
  for (const cv::Rect& w : windows_) DetectInWindow(bgr, predicate.Lut(), w, 0, &out);
  return out;
}

std::vector<MarkerCandidate> MarkerDetector::DetectInRegions(const cv::Mat& bgr, const ColourPredicate& predicate,
                                                             const std::vector<cv::Rect>& regions) {
  CheckInputs(bgr, predicate);
  const cv::Rect image(0, 0, bgr.cols, bgr.rows);
  // The lattice search runs in each region and every pixel is tested in its centre (where the
  // marker is predicted: a sticker seen edge-on may hold a single predicate-positive pixel); the
  // fine stage runs in small windows around what they found (a blob seen from two regions gives
  // one window after merging).
  std::vector<cv::Rect>& areas = areas_;
  std::vector<cv::Rect>& cores = cores_;
  areas.clear();
  cores.clear();
  const int d = options_.region_dense_half_px;
  for (const cv::Rect& r : regions) {
    const cv::Rect clipped = r & image;
    if (clipped.width < 3 || clipped.height < 3) continue;
    areas.push_back(clipped);
    if (options_.region_step > 1 && d > 0) {
      const cv::Rect core = cv::Rect(r.x + r.width / 2 - d, r.y + r.height / 2 - d, 2 * d + 1, 2 * d + 1) & clipped;
      if (core.area() > 0) cores.push_back(core);
    }
  }
  windows_.clear();
  DenseWindows(bgr, predicate.Lut(), cores, &windows_, &searched_);
  if (!areas.empty()) CoarseWindows(bgr, predicate.Lut(), areas, options_.region_step, true, searched_, &windows_);
  MergeOverlapping(&windows_);
  found_.clear();
  for (const cv::Rect& w : windows_) DetectInWindow(bgr, predicate.Lut(), w, 0, &found_);
  std::vector<MarkerCandidate> out;
  for (const MarkerCandidate& m : found_) {
    bool dup = false;
    for (const MarkerCandidate& o : out) dup |= (o.centre_px - m.centre_px).squaredNorm() < 1.0;
    if (!dup) out.push_back(m);
  }
  return out;
}

void MarkerDetector::DetectInWindow(const cv::Mat& bgr, const uint8_t* lut, const cv::Rect& win, int depth,
                                    std::vector<MarkerCandidate>* out) {
  const bool regrow = depth == 0;
  Scratch& sc = scratch_[depth];
  const int w = win.width, h = win.height;
  const int words = (w + 63) / 64;
  const size_t nwords = static_cast<size_t>(words) * h;
  sc.bits.resize(nwords);
  sc.dilated.resize(nwords);
  sc.eroded.resize(nwords);
  // Predicate scores and the binary mask (one bit per pixel) of the window.
  PredicateMask(bgr, lut, win, sc.bits.data());
  auto bits_row = [&](const std::vector<uint64_t>& v, int y) { return v.data() + static_cast<size_t>(y) * words; };
  // The raw mask dilated by two pixels (a 5x5 square): the rim searched around each component.
  // Interior pixels: set with all four neighbours set (the mask eroded by a cross).
  {
    std::vector<uint64_t>& hor = sc.tmp;
    hor.resize(nwords);
    for (int y = 0; y < h; ++y) {
      const uint64_t* b = bits_row(sc.bits, y);
      uint64_t* o = hor.data() + static_cast<size_t>(y) * words;
      for (int i = 0; i < words; ++i)
        o[i] = b[i] | ShiftedWord(b, words, i, 1) | ShiftedWord(b, words, i, 2) | ShiftedWord(b, words, i, -1) |
               ShiftedWord(b, words, i, -2);
    }
    const uint64_t last_mask = (w & 63) ? (uint64_t{1} << (w & 63)) - 1 : ~uint64_t{0};
    for (int y = 0; y < h; ++y) {
      uint64_t* d = sc.dilated.data() + static_cast<size_t>(y) * words;
      const int k0 = std::max(0, y - 2), k1 = std::min(h - 1, y + 2);
      for (int i = 0; i < words; ++i) {
        uint64_t v = 0;
        for (int k = k0; k <= k1; ++k) v |= hor[static_cast<size_t>(k) * words + i];
        d[i] = v;
      }
      d[words - 1] &= last_mask;
      uint64_t* e = sc.eroded.data() + static_cast<size_t>(y) * words;
      if (y == 0 || y == h - 1) {
        std::fill(e, e + words, 0);
        continue;
      }
      const uint64_t* b = bits_row(sc.bits, y);
      const uint64_t* up = bits_row(sc.bits, y - 1);
      const uint64_t* dn = bits_row(sc.bits, y + 1);
      for (int i = 0; i < words; ++i)
        e[i] = b[i] & ShiftedWord(b, words, i, 1) & ShiftedWord(b, words, i, -1) & up[i] & dn[i];
    }
  }
  // Components of the raw mask.
  const int n = LabelBitRuns(sc.bits.data(), words, h, &sc.runs, &sc.parent, &sc.compact);
  if (n == 0) return;
  std::vector<Component>& comps = sc.comps;
  comps.assign(n, Component{});
  for (const Run& r : sc.runs) {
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
    const uint8_t* p = bgr.ptr<uint8_t>(win.y + r.y) + 3 * (win.x + r.x0);
    int score = 0;
    for (int x = r.x0; x <= r.x1; ++x, p += 3) score += lut[ColourPredicate::LutIndex(p[0], p[1], p[2])];
    c.score += score;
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
          u.n += b.n;
          u.sx += b.sx;
          u.sy += b.sy;
          u.sxx += b.sxx;
          u.syy += b.syy;
          u.sxy += b.sxy;
          u.score += b.score;
          if (u.n > options_.max_area_px) continue;
          const double mx = u.sx / u.n, my = u.sy / u.n;
          const double cxx = u.sxx / u.n - mx * mx + 1.0 / 12, cyy = u.syy / u.n - my * my + 1.0 / 12;
          const double cxy = u.sxy / u.n - mx * my;
          const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
          const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
          const double el = std::sqrt((tr / 2 + disc) / std::max(1e-6, tr / 2 - disc));
          if (el > options_.merge_max_elongation) continue;
          u.x0 = std::min(a.x0, b.x0);
          u.x1 = std::max(a.x1, b.x1);
          u.y0 = std::min(a.y0, b.y0);
          u.y1 = std::max(a.y1, b.y1);
          a = u;
          b.n = 0;
          b.merged_into = i;
          merged = true;
        }
      }
    }
  }
  // The 3x3 median (binary majority: >= 5 of 9 set, outside the window 0) of Algorithm 1 line 3,
  // evaluated only where it decides something: does component `ci` (with what merged into it)
  // hold a pixel that survives it?
  auto has_median_core = [&](int ci) {
    auto root = [&](int k) {
      while (comps[k].merged_into >= 0) k = comps[k].merged_into;
      return k;
    };
    for (const Run& r : sc.runs) {
      if (root(r.label) != ci) continue;
      const uint64_t* up = r.y > 0 ? bits_row(sc.bits, r.y - 1) : nullptr;
      const uint64_t* mid = bits_row(sc.bits, r.y);
      const uint64_t* dn = r.y + 1 < h ? bits_row(sc.bits, r.y + 1) : nullptr;
      for (int x = r.x0; x <= r.x1; ++x) {
        int count = 0;
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx;
          if (xx < 0 || xx >= w) continue;
          count += Bit(mid, xx) + (up ? Bit(up, xx) : 0) + (dn ? Bit(dn, xx) : 0);
        }
        if (count >= 5) return true;
      }
    }
    return false;
  };

  const cv::Rect image(0, 0, bgr.cols, bgr.rows);
  for (int ci = 0; ci < n; ++ci) {
    const Component& c = comps[ci];
    if (c.n <= 0) continue;
    // A component cut by the window's edge (not the image's) gets a second look in a larger window.
    const bool cut = (c.x0 == 0 && win.x > 0) || (c.y0 == 0 && win.y > 0) || (c.x1 == w - 1 && win.x + w < bgr.cols) ||
                     (c.y1 == h - 1 && win.y + h < bgr.rows);
    if (cut && regrow) {
      const int grow = std::max(8, std::max(c.x1 - c.x0, c.y1 - c.y0));
      cv::Rect bigger(win.x + c.x0 - grow, win.y + c.y0 - grow, c.x1 - c.x0 + 1 + 2 * grow, c.y1 - c.y0 + 1 + 2 * grow);
      bigger &= image;
      // The grown window re-finds this component; drop candidates it would duplicate later.
      again_.clear();
      DetectInWindow(bgr, lut, bigger, depth + 1, &again_);
      const Eigen::Vector2d own((c.sx / c.n) + win.x, (c.sy / c.n) + win.y);
      for (const MarkerCandidate& m : again_) {
        if ((m.centre_px - own).norm() > 0.5 * grow + 2) continue;  // only this component's
        bool dup = false;
        for (const MarkerCandidate& o : *out) dup |= (o.centre_px - m.centre_px).norm() < 1.0;
        if (!dup) out->push_back(m);
      }
      continue;
    }
    if (c.n > options_.max_area_px) continue;
    if (auto m = Measure(bgr, lut, win, sc, c, [&] { return !options_.median_filter || has_median_core(ci); }))
      out->push_back(*m);
  }
}

std::optional<MarkerCandidate> MarkerDetector::Measure(const cv::Mat& bgr, const uint8_t* lut, const cv::Rect& win,
                                                       const Scratch& sc, const Component& c,
                                                       const std::function<bool()>& has_core) {
  const int w = win.width, h = win.height;
  const int words = (w + 63) / 64;
  // Sub-pixel centroid. Interior pixels (the component eroded by one) weigh 1 (kContrast) or
  // their score (kPredicate); rim pixels, out to two pixels beyond the component (anti-aliasing
  // and optical blur), weigh by how much marker colour they hold.
  const int rim = 2;
  const int bx0 = std::max(0, win.x + c.x0 - rim), by0 = std::max(0, win.y + c.y0 - rim);
  const int bx1 = std::min(bgr.cols - 1, win.x + c.x1 + rim), by1 = std::min(bgr.rows - 1, win.y + c.y1 + rim);
  bool contrast = options_.weighting == CentroidWeighting::kContrast;
  Eigen::Vector3d bg(0, 0, 0), fg(0, 0, 0);
  Eigen::Matrix3d bg_plane = Eigen::Matrix3d::Zero();  // rows: b0, bx, by; columns: B, G, R
  double bg_cx = 0, bg_cy = 0;
  double shade_lo = 1, shade_hi = 1;  // the background's shading about the plane seen on the ring
  if (contrast) {
    // Local background: a plane per channel, b(x, y) = b0 + bx (x - cx) + by (y - cy), fitted to
    // the ring just outside the weighted box (predicate-rejected pixels only), so shading
    // across the sticker does not pull the rim weights one way.
    const int rx0 = bx0 - 1, ry0 = by0 - 1, rx1 = bx1 + 1, ry1 = by1 + 1;
    const double cx = 0.5 * (rx0 + rx1), cy = 0.5 * (ry0 + ry1);
    // Two passes: the second drops ring pixels far from the first plane (a dark crease, the
    // edge of the face, a neighbouring sticker's rim), so they do not tilt the plane.
    // The ring's pixels (border of the box, inside the image, rejected by the predicate).
    Ring& ring = ring_;
    ring.Clear();
    auto add = [&](int ix, int iy) {
      if (ix < 0 || iy < 0 || ix >= bgr.cols || iy >= bgr.rows) return;
      const uint8_t* p = bgr.ptr<uint8_t>(iy) + 3 * ix;
      const int x = ix - win.x, y = iy - win.y;
      const bool accepted = x >= 0 && y >= 0 && x < w && y < h ? Bit(sc.bits.data() + static_cast<size_t>(y) * words, x)
                                                               : lut[ColourPredicate::LutIndex(p[0], p[1], p[2])] != 0;
      if (!accepted) ring.Add(static_cast<float>(ix - cx), static_cast<float>(iy - cy), p);
    };
    for (int ix = rx0; ix <= rx1; ++ix) add(ix, ry0), add(ix, ry1);
    for (int iy = ry0 + 1; iy < ry1; ++iy) add(rx0, iy), add(rx1, iy);
    const int nr = static_cast<int>(ring.x.size());
    int nb = 0;
    float plane[3][3];  // [channel][b0, bx, by] of the first pass
    for (int pass = 0; pass < 2; ++pass) {
      // Normal equations of [1 x y] b = colour, accumulated in scalars.
      double s1 = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0, sc3[3] = {0, 0, 0}, sxc[3] = {0, 0, 0},
             syc[3] = {0, 0, 0};
      nb = 0;
      for (int i = 0; i < nr; ++i) {
        const float x = ring.x[i], y = ring.y[i];
        const float c0 = ring.c[0][i], c1 = ring.c[1][i], c2 = ring.c[2][i];
        if (pass == 1 && ring.outlier[i]) continue;
        s1 += 1, sx += x, sy += y, sxx += x * x, sxy += x * y, syy += y * y;
        sc3[0] += c0, sc3[1] += c1, sc3[2] += c2;
        sxc[0] += x * c0, sxc[1] += x * c1, sxc[2] += x * c2;
        syc[0] += y * c0, syc[1] += y * c1, syc[2] += y * c2;
        ++nb;
      }
      if (nb == 0) break;
      Eigen::Matrix3d A;
      A << s1, sx, sy, sx, sxx, sxy, sy, sxy, syy;
      Eigen::Matrix3d B;
      for (int k = 0; k < 3; ++k) B(0, k) = sc3[k], B(1, k) = sxc[k], B(2, k) = syc[k];
      if (nb >= 8 && std::abs(A.determinant()) > 1e-6) {
        bg_plane = A.inverse() * B;
      } else {
        bg_plane.setZero();
        for (int k = 0; k < 3; ++k) bg_plane(0, k) = sc3[k] / s1;
      }
      if (pass == 1) break;
      // Ring pixels more than 20 grey levels from the first plane; none: the second pass is the first.
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j) plane[k][j] = static_cast<float>(bg_plane(j, k));
      ring.outlier.resize(nr);
      int outliers = 0;
      for (int i = 0; i < nr; ++i) {
        const float x = ring.x[i], y = ring.y[i];
        const float e0 = ring.c[0][i] - (plane[0][0] + plane[0][1] * x + plane[0][2] * y);
        const float e1 = ring.c[1][i] - (plane[1][0] + plane[1][1] * x + plane[1][2] * y);
        const float e2 = ring.c[2][i] - (plane[2][0] + plane[2][1] * x + plane[2][2] * y);
        ring.outlier[i] = e0 * e0 + e1 * e1 + e2 * e2 > 400.0f;
        outliers += ring.outlier[i];
      }
      if (outliers == 0) break;
    }
    // The background's shading range (shaded_background): the ring's outliers (above) that are the
    // same surface under other light (a colour k x the plane's, within shade_residual grey levels of
    // that line: a crease, a lit lip), min_shaded_ring_px of them at least, widen [shade_lo,
    // shade_hi] from [1, 1]. A ring without outliers keeps the plain model, bit for bit.
    if (options_.shaded_background && nb >= 8) {
      double lo = 1, hi = 1;
      int shaded_count = 0;
      for (int i = 0; i < nr; ++i) {
        if (!ring.outlier[i]) continue;
        const float x = ring.x[i], y = ring.y[i];
        double ss = 0, cs = 0, cc = 0;
        for (int k = 0; k < 3; ++k) {
          const double s = bg_plane(0, k) + bg_plane(1, k) * x + bg_plane(2, k) * y;
          ss += s * s, cs += ring.c[k][i] * s, cc += static_cast<double>(ring.c[k][i]) * ring.c[k][i];
        }
        if (!(ss > 100)) continue;
        const double shade = cs / ss;
        if (cc - shade * cs > options_.shade_residual * options_.shade_residual) continue;
        lo = std::min(lo, std::max(options_.min_shade, shade));
        hi = std::max(hi, std::min(options_.max_shade, shade));
        ++shaded_count;
      }
      if (shaded_count >= options_.min_shaded_ring_px) shade_lo = lo, shade_hi = hi;
    }
    bg_cx = cx;
    bg_cy = cy;
    bg = bg_plane.row(0).transpose();
    int nf = 0;
    for (int pass = 0; pass < 2 && nf == 0; ++pass) {
      const std::vector<uint64_t>& mask = pass == 0 ? sc.eroded : sc.bits;
      double f0 = 0, f1 = 0, f2 = 0;
      for (int y = c.y0; y <= c.y1; ++y) {
        const uint64_t* mrow = mask.data() + static_cast<size_t>(y) * words;
        const uint8_t* p = bgr.ptr<uint8_t>(win.y + y) + 3 * win.x;
        for (int x = c.x0; x <= c.x1; ++x)
          if (Bit(mrow, x)) f0 += p[3 * x], f1 += p[3 * x + 1], f2 += p[3 * x + 2], ++nf;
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
  const bool shaded = contrast && (shade_lo < 1 || shade_hi > 1);
  const double mm = fg.squaredNorm();
  double sw = 0, swx = 0, swy = 0, swxx = 0, swyy = 0, swxy = 0;
  // The centre's weights under the shaded background (shaded_background; the gates, area and shape
  // keep the plain model's, which they were tuned with).
  double ssw = 0, sswx = 0, sswy = 0;
  // The weighted box clipped to the window (the dilated mask is zero outside it).
  const int wx0 = std::max(bx0, win.x), wx1 = std::min(bx1, win.x + w - 1);
  for (int iy = std::max(by0, win.y); iy <= std::min(by1, win.y + h - 1); ++iy) {
    const int y = iy - win.y;
    const uint64_t* dil = sc.dilated.data() + static_cast<size_t>(y) * words;
    const uint64_t* ero = sc.eroded.data() + static_cast<size_t>(y) * words;
    const uint8_t* row = bgr.ptr<uint8_t>(iy);
    // Background plane along this row: bg(ix) = row_bg + ix * step_bg.
    double row_bg[3], step_bg[3];
    for (int k = 0; k < 3; ++k) {
      step_bg[k] = bg_plane(1, k);
      row_bg[k] = bg_plane(0, k) - bg_plane(1, k) * bg_cx + bg_plane(2, k) * (iy - bg_cy);
    }
    double rw = 0, rwx = 0, rwxx = 0, srw = 0, srwx = 0;
    for (int ix = wx0; ix <= wx1; ++ix) {
      const int x = ix - win.x;
      if (!Bit(dil, x)) continue;
      const uint8_t* p = row + 3 * ix;
      double wgt, wgt_shaded = -1;  // -1: the centre's weight is wgt
      if (contrast) {
        if (Bit(ero, x)) {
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
          if (shaded && e2 > 1e-9) {
            // The background under this pixel may be shaded otherwise (shaded_background): the
            // pixel as a m + beta s (m the marker's colour, s the plane's), the background's share
            // read as (1 - a) k s with the shading k held to the ring's [shade_lo, shade_hi].
            const double s0 = row_bg[0] + step_bg[0] * ix, s1 = row_bg[1] + step_bg[1] * ix,
                         s2 = row_bg[2] + step_bg[2] * ix;
            const double p0 = p[0], p1 = p[1], p2 = p[2];
            const double ss = s0 * s0 + s1 * s1 + s2 * s2, ms = fg[0] * s0 + fg[1] * s1 + fg[2] * s2;
            const double cm = p0 * fg[0] + p1 * fg[1] + p2 * fg[2], cs = p0 * s0 + p1 * s1 + p2 * s2;
            const double det = mm * ss - ms * ms;
            if (det > 1e-6 * mm * ss) {
              const double am = (cm * ss - cs * ms) / det;
              const double beta = (mm * cs - ms * cm) / det;
              const double k = am < 1 ? beta / (1 - am) : 1.0;
              const double kc = std::clamp(k, shade_lo, shade_hi);
              if (kc != 1.0) {
                // c = k s + a (m - k s): a for the held shading (k = 1: the plain model above).
                const double q0 = p0 - kc * s0, q1 = p1 - kc * s1, q2 = p2 - kc * s2;
                const double r0 = fg[0] - kc * s0, r1 = fg[1] - kc * s1, r2 = fg[2] - kc * s2;
                const double rr = r0 * r0 + r1 * r1 + r2 * r2;
                if (rr > 100) {
                  const double qr = q0 * r0 + q1 * r1 + q2 * r2;
                  const double as = qr / rr;
                  const double es2 = q0 * q0 + q1 * q1 + q2 * q2 - as * qr;
                  wgt_shaded = (as < 0.05 || es2 > max_e2) ? 0.0 : std::min(1.0, as);
                }
              }
            }
          }
        }
      } else {
        wgt = lut[ColourPredicate::LutIndex(p[0], p[1], p[2])] / 255.0;
      }
      if (shaded) {
        const double wc = wgt_shaded >= 0 ? wgt_shaded : wgt;
        srw += wc;
        srwx += wc * ix;
      }
      if (wgt == 0.0) continue;
      rw += wgt;
      rwx += wgt * ix;
      rwxx += wgt * ix * ix;
    }
    ssw += srw;
    sswx += srwx;
    sswy += srw * iy;
    sw += rw;
    swx += rwx;
    swy += rw * iy;
    swxx += rwxx;
    swyy += rw * iy * iy;
    swxy += rwx * iy;
  }
  if (sw <= 0) return std::nullopt;
  // Gating on the weighted area and shape (second moments with a pixel's own 1/12 px^2).
  const double area = sw;
  if (area > options_.max_area_px) return std::nullopt;
  const double mx = swx / sw, my = swy / sw;
  const double cxx = swxx / sw - mx * mx + 1.0 / 12, cyy = swyy / sw - my * my + 1.0 / 12;
  const double cxy = swxy / sw - mx * my;
  const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
  const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
  const double l1 = tr / 2 + disc, l2 = std::max(1e-6, tr / 2 - disc);
  const double elongation = std::sqrt(l1 / l2);
  const double fill = area / (4 * M_PI * std::sqrt(l1 * l2));
  if (area < options_.min_area_px) return std::nullopt;
  if (elongation > options_.max_elongation || fill < options_.min_fill) return std::nullopt;
  // A 3x3-majority core (the median filter, Algorithm 1 line 3) marks a solid blob. A component
  // without one is thinner than 2 px or smaller than 2x3 px: a speck when it is compact, a sticker
  // seen edge-on when it is a short line (a disc tilted by theta is an ellipse of elongation
  // 1/cos(theta); the synthetic subject's eye_outer_r at ~80 deg is one predicate-positive column,
  // weighted area 8-10 px). A compact core-less blob needs twice the minimum area. The median only
  // decides this, so it is evaluated only here, for small round blobs.
  if (area < 2.0 * options_.min_area_px && elongation < options_.min_coreless_elongation && !has_core())
    return std::nullopt;
  MarkerCandidate m;
  m.centre_px = shaded && ssw > 0.5 * sw ? Eigen::Vector2d(sswx / ssw, sswy / ssw) : Eigen::Vector2d(mx, my);
  m.area_px = area;
  m.elongation = elongation;
  m.fill = fill;
  m.mean_score = c.score / c.n;
  m.box = cv::Rect(win.x + c.x0, win.y + c.y0, c.x1 - c.x0 + 1, c.y1 - c.y0 + 1);
  if (contrast) {
    m.marker_bgr = fg.cast<float>();
    // The background plane at the centroid.
    for (int k = 0; k < 3; ++k)
      m.background_bgr[k] =
          static_cast<float>(bg_plane(0, k) + bg_plane(1, k) * (mx - bg_cx) + bg_plane(2, k) * (my - bg_cy));
  }
  return m;
}

std::vector<MarkerCandidate> DetectMarkers(const cv::Mat& bgr, const ColourPredicate& predicate,
                                           const DetectionOptions& options) {
  MarkerDetector detector(options);
  return detector.Detect(bgr, predicate);
}

}  // namespace facecap
