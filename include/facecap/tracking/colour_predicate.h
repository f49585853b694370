// A trained colour predicate for coloured stickers (Kjeldsen & Kender 1996, "Finding skin in
// color images"): a lookup table over a colour space that separates chromaticity from
// brightness, built from positive samples (marker pixels) and negative samples (face, background).
//
// Training space: normalised rg chromaticity r = R/(R+G+B), g = G/(R+G+B), quantised into
// kChromaBins x kChromaBins cells; brightness S = R+G+B only gates (too dark: chromaticity is noise;
// too bright: saturated highlights). Positive and negative histograms are smoothed (the K&K
// "Gaussian spreading" of each sample), and a cell's score is P/(P+N) with the two normalised by
// their sample counts. For speed the score is then baked into a 32x32x32 table indexed by the top
// five bits of B, G and R of a packed BGR pixel (one load per pixel, see marker_detector.h).
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace facecap {

// Options for ColourPredicate::Train.
struct ColourTrainingOptions {
  double positive_spread_bins = 1.0;  // Gaussian sigma spreading each positive sample (K&K)
  double negative_spread_bins = 0.7;  // narrower for negatives, so nearby hues stay positive
  double accept_score = 0.5;          // P/(P+N) at or above which a cell is "marker"
  double negative_prior = 1.0;        // weight of the negative histogram (higher = stricter)
  double brightness_margin = 0.6;     // gate = [margin * 1st pct, 1/margin * 99th pct] of positives
  void Check() const;                 // throws facecap::Error when out of range
};

// How well the training samples separate (reported to the user after training).
struct ColourSeparability {
  int positive_count = 0;
  int negative_count = 0;
  double recall = 0;               // fraction of positive samples the trained predicate accepts
  double precision = 0;            // accepted positives / all accepted samples (class counts equalised)
  double false_positive_rate = 0;  // fraction of negative samples accepted
  double bhattacharyya = 0;        // overlap of the smoothed P and N histograms, 0 = disjoint, 1 = equal
};

class ColourPredicate {
 public:
  static constexpr int kChromaBins = 32;  // r and g quantisation
  static constexpr int kLutBits = 5;      // per channel in the packed-pixel table

  ColourPredicate();  // accepts nothing until trained or loaded

  // Trains from BGR samples (CV_8UC3 pixels as cv::Vec3b). Throws facecap::Error when either
  // set is empty or no positive sample is bright enough to have a chromaticity.
  static ColourPredicate Train(const std::vector<cv::Vec3b>& positive_bgr, const std::vector<cv::Vec3b>& negative_bgr,
                               const ColourTrainingOptions& options = {}, ColourSeparability* separability = nullptr);

  // Score 0..255 of one BGR pixel (255 = certainly marker); 0 when rejected.
  uint8_t Score(const cv::Vec3b& bgr) const { return lut_[LutIndex(bgr[0], bgr[1], bgr[2])]; }
  bool Accepts(const cv::Vec3b& bgr) const { return Score(bgr) != 0; }
  // The packed-pixel table: index = (B>>3)<<10 | (G>>3)<<5 | (R>>3).
  static int LutIndex(uint8_t b, uint8_t g, uint8_t r) { return ((b >> 3) << 10) | ((g >> 3) << 5) | (r >> 3); }
  const uint8_t* Lut() const { return lut_.data(); }

  // Score image (CV_8UC1, 0 = rejected) of a BGR image, for the live mask preview.
  cv::Mat Mask(const cv::Mat& bgr) const;

  // Evaluates the separability of any labelled samples with this predicate.
  ColourSeparability Evaluate(const std::vector<cv::Vec3b>& positive_bgr,
                              const std::vector<cv::Vec3b>& negative_bgr) const;

  const std::string& name() const { return name_; }
  void set_name(std::string name) { name_ = std::move(name); }
  bool IsTrained() const { return trained_; }
  int min_brightness() const { return min_brightness_; }
  int max_brightness() const { return max_brightness_; }
  // Mean positive / negative training colour (BGR, 0..255), for contrast-weighted centroids.
  const cv::Vec3f& positive_mean_bgr() const { return positive_mean_bgr_; }
  const cv::Vec3f& negative_mean_bgr() const { return negative_mean_bgr_; }

  // The same predicate under other light (issue 11): von Kries' diagonal model, each channel of
  // the light scaled by gain_bgr against the light it was trained in, so a pixel scores as
  // pixel / gain would have (chromaticity and brightness gates both follow the light). Gains are
  // absolute (against training), not relative to this predicate's. Throws facecap::Error for a
  // gain outside [0.05, 20].
  ColourPredicate UnderLight(const cv::Vec3d& gain_bgr) const;
  const cv::Vec3d& light_gain_bgr() const { return light_gain_bgr_; }  // {1, 1, 1} as trained

  // JSON form {"format":"facecap-colour-predicate","version":1,...}; FromJson throws
  // facecap::Error naming `source` and the bad field.
  nlohmann::json ToJson() const;
  static ColourPredicate FromJson(const nlohmann::json& json, const std::string& source);
  void Save(const std::string& path) const;  // throws facecap::Error on I/O failure
  static ColourPredicate Load(const std::string& path);

  // A preset from assets/colours/<name>.json ("blue", "green", "red", "yellow"), or a file path.
  static ColourPredicate LoadPresetOrFile(const std::string& name_or_path);

 private:
  void Bake();  // table_ + gates + light_gain_bgr_ -> lut_

  std::string name_;
  bool trained_ = false;
  int min_brightness_ = 0, max_brightness_ = 765;  // gates on R+G+B
  std::vector<uint8_t> table_;                     // kChromaBins^2 scores, [g_bin * bins + r_bin]
  cv::Vec3f positive_mean_bgr_{0, 0, 0}, negative_mean_bgr_{0, 0, 0};
  std::vector<uint8_t> lut_;  // 32^3 packed-pixel scores
  cv::Vec3d light_gain_bgr_{1, 1, 1};
};

// Collects the BGR pixels of `bgr` where `mask` is non-zero (the user's brush strokes).
// Throws facecap::Error when sizes or types differ.
std::vector<cv::Vec3b> SamplesUnderMask(const cv::Mat& bgr, const cv::Mat& mask);

}  // namespace facecap
