#include "facecap/tracking/colour_predicate.h"
#include "facecap/core/assets.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/core/json_file.h"

namespace facecap {
namespace {

constexpr int kBins = ColourPredicate::kChromaBins;
constexpr int kLutSize = 1 << (3 * ColourPredicate::kLutBits);
constexpr int kMinChromaBrightness = 24;  // below this R+G+B, chromaticity is mostly noise

// Chromaticity cell of a colour (sum > 0).
int ChromaCell(double b, double g, double r) {
  const double s = b + g + r;
  const int rb = std::min(kBins - 1, static_cast<int>(r / s * kBins));
  const int gb = std::min(kBins - 1, static_cast<int>(g / s * kBins));
  return gb * kBins + rb;
}

// Separable Gaussian blur of a kBins x kBins histogram (the K&K spreading of samples).
std::vector<double> Spread(const std::vector<double>& h, double sigma) {
  if (sigma <= 0) return h;
  const int radius = std::max(1, static_cast<int>(std::ceil(3 * sigma)));
  std::vector<double> kernel(2 * radius + 1);
  for (int i = -radius; i <= radius; ++i) kernel[i + radius] = std::exp(-0.5 * i * i / (sigma * sigma));
  std::vector<double> tmp(h.size(), 0.0), out(h.size(), 0.0);
  for (int y = 0; y < kBins; ++y)
    for (int x = 0; x < kBins; ++x)
      for (int k = -radius; k <= radius; ++k) {
        const int xx = x + k;
        if (xx >= 0 && xx < kBins) tmp[y * kBins + x] += kernel[k + radius] * h[y * kBins + xx];
      }
  for (int y = 0; y < kBins; ++y)
    for (int x = 0; x < kBins; ++x)
      for (int k = -radius; k <= radius; ++k) {
        const int yy = y + k;
        if (yy >= 0 && yy < kBins) out[y * kBins + x] += kernel[k + radius] * tmp[yy * kBins + x];
      }
  return out;
}

}  // namespace

void ColourTrainingOptions::Check() const {
  if (!(positive_spread_bins >= 0 && positive_spread_bins < 8))
    throw Error("colour training: positive_spread_bins must be in [0, 8)");
  if (!(negative_spread_bins >= 0 && negative_spread_bins < 8))
    throw Error("colour training: negative_spread_bins must be in [0, 8)");
  if (!(accept_score > 0 && accept_score < 1)) throw Error("colour training: accept_score must be in (0, 1)");
  if (!(negative_prior > 0)) throw Error("colour training: negative_prior must be positive");
  if (!(brightness_margin > 0 && brightness_margin <= 1))
    throw Error("colour training: brightness_margin must be in (0, 1]");
}

ColourPredicate::ColourPredicate() : table_(kBins * kBins, 0), lut_(kLutSize, 0) {}

ColourPredicate ColourPredicate::Train(const std::vector<cv::Vec3b>& positive_bgr,
                                       const std::vector<cv::Vec3b>& negative_bgr, const ColourTrainingOptions& options,
                                       ColourSeparability* separability) {
  options.Check();
  if (positive_bgr.empty()) throw Error("colour training: no positive (marker) samples");
  if (negative_bgr.empty()) throw Error("colour training: no negative (background) samples");

  std::vector<double> P(kBins * kBins, 0.0), N(kBins * kBins, 0.0);
  std::vector<int> sums;
  cv::Vec3d pos_sum(0, 0, 0), neg_sum(0, 0, 0);
  for (const cv::Vec3b& c : positive_bgr) {
    const int s = c[0] + c[1] + c[2];
    if (s < kMinChromaBrightness) continue;
    P[ChromaCell(c[0], c[1], c[2])] += 1;
    sums.push_back(s);
    pos_sum += cv::Vec3d(c[0], c[1], c[2]);
  }
  if (sums.empty())
    throw Error("colour training: every positive sample is too dark (R+G+B < " + std::to_string(kMinChromaBrightness) +
                ") to have a chromaticity");
  int neg_used = 0;
  for (const cv::Vec3b& c : negative_bgr) {
    neg_sum += cv::Vec3d(c[0], c[1], c[2]);
    const int s = c[0] + c[1] + c[2];
    if (s < kMinChromaBrightness) continue;
    N[ChromaCell(c[0], c[1], c[2])] += 1;
    ++neg_used;
  }

  ColourPredicate pred;
  std::sort(sums.begin(), sums.end());
  const int lo = sums[static_cast<size_t>(0.01 * (sums.size() - 1))];
  const int hi = sums[static_cast<size_t>(0.99 * (sums.size() - 1))];
  pred.min_brightness_ = std::max(kMinChromaBrightness, static_cast<int>(std::floor(lo * options.brightness_margin)));
  pred.max_brightness_ = std::min(765, static_cast<int>(std::ceil(hi / options.brightness_margin)));
  pred.positive_mean_bgr_ = cv::Vec3f(pos_sum / static_cast<double>(sums.size()));
  pred.negative_mean_bgr_ = cv::Vec3f(neg_sum / static_cast<double>(negative_bgr.size()));

  const std::vector<double> Ps = Spread(P, options.positive_spread_bins);
  const std::vector<double> Ns = Spread(N, options.negative_spread_bins);
  double p_total = 0, n_total = 0;
  for (size_t i = 0; i < Ps.size(); ++i) p_total += Ps[i], n_total += Ns[i];
  double p_max = 0;
  for (double v : Ps) p_max = std::max(p_max, v / p_total);
  double bc = 0;
  for (size_t i = 0; i < Ps.size(); ++i) {
    const double p = Ps[i] / p_total;
    const double n = n_total > 0 ? Ns[i] / n_total : 0.0;
    bc += std::sqrt(p * n);
    // Cells the positives barely reach stay rejected: the smoothed tail is not evidence.
    if (p < 1e-3 * p_max) continue;
    const double score = p / (p + options.negative_prior * n);
    if (score >= options.accept_score)
      pred.table_[i] = static_cast<uint8_t>(std::clamp(std::lround(255 * score), 1L, 255L));
  }
  (void)neg_used;
  pred.trained_ = true;
  pred.Bake();
  if (separability) {
    *separability = pred.Evaluate(positive_bgr, negative_bgr);
    separability->bhattacharyya = bc;
  }
  return pred;
}

void ColourPredicate::Bake() {
  // Each 8x8x8 cell of the packed table takes the mean score of 8 sub-points when at least half
  // of them are accepted, so the table's boundary follows the chromaticity boundary. Under other
  // light (UnderLight) a sub-point is scored as its value divided by the light's gain.
  const int q = 1 << (8 - kLutBits);
  float value[3][64];  // per channel: the two sub-points of each of the 32 cells, light removed
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < 32; ++c)
      for (int sub = 0; sub < 2; ++sub)
        value[k][2 * c + sub] = static_cast<float>((c * q + (sub ? 0.75 : 0.25) * q) / light_gain_bgr_[k]);
  const float lo = static_cast<float>(min_brightness_), hi = static_cast<float>(max_brightness_);
  const bool as_trained = light_gain_bgr_ == cv::Vec3d(1, 1, 1);
  for (int b5 = 0; b5 < 32; ++b5)
    for (int g5 = 0; g5 < 32; ++g5)
      for (int r5 = 0; r5 < 32; ++r5) {
        int accepted = 0, total = 0;
        for (int sb = 0; sb < 2; ++sb)
          for (int sg = 0; sg < 2; ++sg)
            for (int sr = 0; sr < 2; ++sr) {
              const float b = value[0][2 * b5 + sb], g = value[1][2 * g5 + sg], r = value[2][2 * r5 + sr];
              const float s = b + g + r;
              if (s < lo || s > hi) continue;
              int score;
              if (as_trained) {  // the exact cells of training (ChromaCell), bit for bit
                score = table_[ChromaCell(b, g, r)];
              } else {
                const float inv = kBins / s;
                const int rb = std::min(kBins - 1, static_cast<int>(r * inv));
                const int gb = std::min(kBins - 1, static_cast<int>(g * inv));
                score = table_[gb * kBins + rb];
              }
              if (score > 0) ++accepted, total += score;
            }
        lut_[(b5 << 10) | (g5 << 5) | r5] = accepted >= 4 ? static_cast<uint8_t>(total / accepted) : 0;
      }
}

ColourPredicate ColourPredicate::UnderLight(const cv::Vec3d& gain_bgr) const {
  for (int k = 0; k < 3; ++k)
    if (!(gain_bgr[k] >= 0.05 && gain_bgr[k] <= 20))
      throw Error("colour predicate: light gain " + std::to_string(gain_bgr[k]) + " of channel " + "BGR"[k] +
                  " is outside [0.05, 20]");
  ColourPredicate p = *this;
  p.light_gain_bgr_ = gain_bgr;
  if (p.trained_) p.Bake();
  return p;
}

cv::Mat ColourPredicate::Mask(const cv::Mat& bgr) const {
  if (bgr.type() != CV_8UC3) throw Error("colour predicate: mask needs an 8-bit BGR image");
  cv::Mat mask(bgr.size(), CV_8UC1);
  for (int y = 0; y < bgr.rows; ++y) {
    const uint8_t* p = bgr.ptr<uint8_t>(y);
    uint8_t* m = mask.ptr<uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x, p += 3) m[x] = lut_[LutIndex(p[0], p[1], p[2])];
  }
  return mask;
}

ColourSeparability ColourPredicate::Evaluate(const std::vector<cv::Vec3b>& positive_bgr,
                                             const std::vector<cv::Vec3b>& negative_bgr) const {
  ColourSeparability s;
  s.positive_count = static_cast<int>(positive_bgr.size());
  s.negative_count = static_cast<int>(negative_bgr.size());
  int tp = 0, fp = 0;
  for (const auto& c : positive_bgr) tp += Accepts(c);
  for (const auto& c : negative_bgr) fp += Accepts(c);
  s.recall = s.positive_count ? static_cast<double>(tp) / s.positive_count : 0.0;
  s.false_positive_rate = s.negative_count ? static_cast<double>(fp) / s.negative_count : 0.0;
  s.precision = (s.recall + s.false_positive_rate) > 0 ? s.recall / (s.recall + s.false_positive_rate) : 0.0;
  return s;
}

nlohmann::json ColourPredicate::ToJson() const {
  nlohmann::json j;
  j["format"] = "facecap-colour-predicate";
  j["version"] = 1;
  j["name"] = name_;
  j["space"] = "rg-chromaticity";
  j["bins"] = kBins;
  j["min_brightness"] = min_brightness_;
  j["max_brightness"] = max_brightness_;
  j["positive_mean_bgr"] = {positive_mean_bgr_[0], positive_mean_bgr_[1], positive_mean_bgr_[2]};
  j["negative_mean_bgr"] = {negative_mean_bgr_[0], negative_mean_bgr_[1], negative_mean_bgr_[2]};
  // Rows of g, each a list of r scores (0..255); rows with no accepted cell are stored empty.
  nlohmann::json rows = nlohmann::json::array();
  for (int g = 0; g < kBins; ++g) {
    nlohmann::json row = nlohmann::json::array();
    bool any = false;
    for (int r = 0; r < kBins; ++r) any |= table_[g * kBins + r] != 0;
    if (any)
      for (int r = 0; r < kBins; ++r) row.push_back(table_[g * kBins + r]);
    rows.push_back(row);
  }
  j["table"] = rows;
  return j;
}

ColourPredicate ColourPredicate::FromJson(const nlohmann::json& j, const std::string& source) {
  auto fail = [&](const std::string& what) { throw Error(source + ": " + what); };
  if (!j.is_object()) fail("not a JSON object");
  if (j.value("format", "") != "facecap-colour-predicate") fail("\"format\" is not \"facecap-colour-predicate\"");
  if (j.value("version", 0) != 1) fail("unsupported \"version\" (expected 1)");
  if (j.value("space", "") != "rg-chromaticity") fail("\"space\" must be \"rg-chromaticity\"");
  if (j.value("bins", 0) != kBins) fail("\"bins\" must be " + std::to_string(kBins));
  ColourPredicate pred;
  try {
    pred.name_ = j.value("name", "");
    pred.min_brightness_ = JsonInt(j.at("min_brightness"), source + ": \"min_brightness\"", 0, 765);
    pred.max_brightness_ = JsonInt(j.at("max_brightness"), source + ": \"max_brightness\"", 0, 765);
    const auto& pm = j.at("positive_mean_bgr");
    const auto& nm = j.at("negative_mean_bgr");
    for (int i = 0; i < 3; ++i) {
      pred.positive_mean_bgr_[i] = pm.at(i).get<float>();
      pred.negative_mean_bgr_[i] = nm.at(i).get<float>();
    }
    const auto& rows = j.at("table");
    if (!rows.is_array() || rows.size() != static_cast<size_t>(kBins))
      fail("\"table\" must hold " + std::to_string(kBins) + " rows");
    for (int g = 0; g < kBins; ++g) {
      const auto& row = rows[g];
      if (row.empty()) continue;
      if (row.size() != static_cast<size_t>(kBins))
        fail("\"table\" row " + std::to_string(g) + " must be empty or hold " + std::to_string(kBins) + " values");
      for (int r = 0; r < kBins; ++r) {
        const int v = JsonInt(row[r], source + ": \"table\" row " + std::to_string(g), 0, 255);
        pred.table_[g * kBins + r] = static_cast<uint8_t>(v);
      }
    }
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("malformed field: ") + e.what());
  }
  if (pred.min_brightness_ < 0 || pred.max_brightness_ > 765 || pred.min_brightness_ >= pred.max_brightness_)
    fail("brightness gates must satisfy 0 <= min_brightness < max_brightness <= 765");
  pred.trained_ = true;
  pred.Bake();
  return pred;
}

void ColourPredicate::Save(const std::string& path) const { WriteFileAtomically(path, ToJson().dump(1) + "\n"); }

ColourPredicate ColourPredicate::Load(const std::string& path) {
  return FromJson(ReadJsonFile(path, "colour predicate"), path);
}

ColourPredicate ColourPredicate::LoadPresetOrFile(const std::string& name_or_path) {
  static const char* kPresets[] = {"blue", "green", "red", "yellow"};
  for (const char* preset : kPresets)
    if (name_or_path == preset) return Load(AssetPath(std::string("colours/") + preset + ".json"));
  return Load(name_or_path);
}

std::vector<cv::Vec3b> SamplesUnderMask(const cv::Mat& bgr, const cv::Mat& mask) {
  if (bgr.type() != CV_8UC3) throw Error("colour samples: image must be 8-bit BGR");
  if (mask.type() != CV_8UC1 || mask.size() != bgr.size())
    throw Error("colour samples: mask must be 8-bit, one channel, the image's size");
  std::vector<cv::Vec3b> out;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x)
      if (mask.at<uint8_t>(y, x)) out.push_back(bgr.at<cv::Vec3b>(y, x));
  return out;
}

}  // namespace facecap
