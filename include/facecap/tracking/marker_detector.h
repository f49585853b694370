// Candidate markers in one image (the paper's Algorithm 1, lines 2-6): colour segmentation with a
// ColourPredicate, 3x3 median filter, connected components, merging of nearby components,
// sub-pixel centroids, gating by area and shape.
//
// Speed (bench/tracking_bench.cc): the search evaluates the packed-pixel table on a sparse lattice
// (1/8 of the pixels at step 2), finds lattice components by row runs of bits, and refines each one
// at full resolution in a small window (bit masks; the median is evaluated only where it decides a
// gate). The region-only search (template initialised) runs the lattice inside windows around the
// predicted markers and tests every pixel near each prediction.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <utility>
#include <vector>

#include "facecap/tracking/colour_predicate.h"

namespace facecap {

// One candidate marker. Pixel convention: pixel (x, y) is centred at integer (x, y) (OpenCV's).
struct MarkerCandidate {
  Eigen::Vector2d centre_px{0, 0};  // sub-pixel centroid in the (distorted) image
  double area_px = 0;               // weighted area, px: interior pixels 1, rim pixels their marker fraction
  double elongation = 1;            // sqrt(lambda_max / lambda_min) of the second moments
  double fill = 1;                  // area / area of the moment ellipse (1 for a filled disc)
  double mean_score = 0;            // mean predicate score of its pixels, 0..255
  cv::Rect box;                     // bounding box, full resolution
  // Mean colour (BGR) of its interior and the local background under its centre (kContrast
  // weighting; zero otherwise): the light adaptation's evidence (colour_adaptation.h).
  Eigen::Vector3f marker_bgr{0, 0, 0}, background_bgr{0, 0, 0};
  bool faint = false;        // found by FindFaintMarker (contrast along the marker's colour), not the predicate
  bool on_epipolar = false;  // faint, found on the epipolar segment of a whole blob (epipolar_faint_search.h)
};

enum class CentroidWeighting {
  kPredicate,  // weights = predicate score of each pixel
  kContrast,   // weights = fraction of marker colour against the local background (anti-aliasing aware)
};

// Options for MarkerDetector.
struct DetectionOptions {
  int search_step = 2;           // full-image lattice step s (1..4; 1 = every pixel): rows every s,
                                 // columns every 2s, odd rows shifted by s (every s x 2s and 2s x s
                                 // rectangle holds a point); 3 is faster but steps over 2 px stickers
  int region_step = 2;           // lattice step in the windows around template markers (rows every
                                 // 2s, columns every s, odd rows shifted by s/2) ...
  int region_dense_half_px = 6;  // ... and every pixel within this many px of each window's centre
                                 // (the predicted marker; one positive pixel of a grazing sticker)
  bool median_filter = true;     // 3x3 median (majority) on the binary mask
  double min_area_px = 5;        // gating: specks below this are dropped
  double max_area_px = 4000;
  double max_elongation = 5.0;           // hair and edges are long and thin (a disc seen at 78 deg: 5)
  double min_coreless_elongation = 1.5;  // no 3x3-majority core: a line this elongated is a sticker
                                         // seen edge-on (min_area_px); rounder, a speck (2 x min_area_px)
  double min_fill = 0.45;                // ragged or hollow shapes are not stickers
  double merge_distance_px = 4.0;        // components whose boxes are this close merge (split stickers) ...
  double merge_max_elongation = 1.6;     // ... when their union is still this round
  int window_margin_px = 3;              // margin around a coarse component for the fine stage
  CentroidWeighting weighting = CentroidWeighting::kContrast;
  // kContrast, the centre only: a rim pixel may mix the marker with the background under other
  // shading than the ring's plane (a crease, a lit lip beside the sticker): its background read as
  // k x the plane's colour, k within the range the ring's outliers show (the same skin, lit
  // otherwise). Gating, area and shape keep the plain model (c = bg + a (marker - bg)).
  bool shaded_background = true;
  double shade_residual = 12;  // a ring outlier within this of the line k x plane (grey levels) is shaded skin ...
  int min_shaded_ring_px = 3;  // ... and this many of them widen k's range from [1, 1]
  double min_shade = 0.3, max_shade = 2.0;  // bounds on k
  void Check() const;                       // throws facecap::Error when out of range
};

// Reusable detector; keeps its scratch buffers between calls (not thread-safe; one per thread).
class MarkerDetector {
 public:
  explicit MarkerDetector(DetectionOptions options = {});

  // Whole image (BGR, CV_8UC3). Throws facecap::Error on a wrong image type or an untrained predicate.
  std::vector<MarkerCandidate> Detect(const cv::Mat& bgr, const ColourPredicate& predicate);
  // Only inside `regions` (clipped to the image; overlapping regions share the lattice, a blob seen
  // from two gives one candidate), every pixel tested within region_dense_half_px of each region's
  // centre. A component cut by a region's edge is re-examined in a grown window so its centroid is whole.
  std::vector<MarkerCandidate> DetectInRegions(const cv::Mat& bgr, const ColourPredicate& predicate,
                                               const std::vector<cv::Rect>& regions);

  const DetectionOptions& options() const { return options_; }

 private:
  struct Component {  // a connected component of a window's mask: pixel moments, score sum, box
    double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, score = 0;
    int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;  // window coordinates, inclusive
    int merged_into = -1;                              // component merging: the survivor's index
  };
  struct Run {
    int y, x0, x1;  // inclusive
    int label;
  };
  struct Scratch {  // one per window depth, kept between calls (no allocation per frame)
    std::vector<uint64_t> bits, dilated, eroded, tmp;  // masks, one bit per pixel, rows of words
    std::vector<Run> runs;
    std::vector<int> parent, compact;
    std::vector<Component> comps;
  };
  static int LabelBitRuns(const uint64_t* bits, int words, int h, std::vector<Run>* runs, std::vector<int>* parent,
                          std::vector<int>* compact);
  // Lattice search of `areas` at step s (brick or tall pattern); appends fine windows around what
  // it finds, except lattice components lying wholly inside a `searched` (densely tested) rectangle.
  void CoarseWindows(const cv::Mat& bgr, const uint8_t* lut, const std::vector<cv::Rect>& areas, int s, bool tall,
                     const std::vector<cv::Rect>& searched, std::vector<cv::Rect>* windows);
  // Every pixel of `cores`; appends a fine window around the predicate-positive pixels of each, and
  // lists the cores in `searched`.
  void DenseWindows(const cv::Mat& bgr, const uint8_t* lut, const std::vector<cv::Rect>& cores,
                    std::vector<cv::Rect>* windows, std::vector<cv::Rect>* searched);
  // depth 0: a search window; depth 1: a window regrown around a component cut by its edge.
  void DetectInWindow(const cv::Mat& bgr, const uint8_t* lut, const cv::Rect& window, int depth,
                      std::vector<MarkerCandidate>* out);
  // Centroid, weighted area and shape of one component of a window; nullopt when gated out.
  std::optional<MarkerCandidate> Measure(const cv::Mat& bgr, const uint8_t* lut, const cv::Rect& window,
                                         const Scratch& scratch, const Component& c,
                                         const std::function<bool()>& has_core);

  DetectionOptions options_;
  std::vector<uint64_t> coarse_bits_;  // lattice stage
  std::vector<Run> runs_;
  std::vector<int> parent_, compact_;
  std::vector<int> bounds_;                 // lattice components: x0 y0 x1 y1 count
  std::vector<std::pair<int, int>> spans_;  // lattice stage: one lattice row's merged column ranges
  std::vector<cv::Rect> windows_, searched_, areas_, cores_;
  std::vector<MarkerCandidate> again_, found_;
  Scratch scratch_[2];
  struct Ring {  // background pixels around a component: position relative to the box centre, BGR
    std::vector<float> x, y, c[3];
    std::vector<uint8_t> outlier;  // far from the first plane fit
    void Clear() { x.clear(), y.clear(), c[0].clear(), c[1].clear(), c[2].clear(); }
    void Add(float px, float py, const uint8_t* bgr) {
      x.push_back(px), y.push_back(py);
      for (int k = 0; k < 3; ++k) c[k].push_back(bgr[k]);
    }
  };
  Ring ring_;
};

// One-shot helpers around MarkerDetector.
std::vector<MarkerCandidate> DetectMarkers(const cv::Mat& bgr, const ColourPredicate& predicate,
                                           const DetectionOptions& options = {});

}  // namespace facecap
