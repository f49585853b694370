#include "facecap/tracking/colour_adaptation.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "facecap/core/error.h"

namespace facecap {
namespace {

double Median(std::vector<double>* v) {
  std::nth_element(v->begin(), v->begin() + v->size() / 2, v->end());
  return (*v)[v->size() / 2];
}

// A colour fit to estimate light from: bright enough for its smallest channel to mean something,
// not clipped.
bool Usable(const Eigen::Vector3f& bgr) {
  return bgr.allFinite() && bgr.minCoeff() >= 8.f && bgr.maxCoeff() <= 250.f && bgr.sum() >= 60.f;
}

}  // namespace

void ColourAdaptationOptions::Check() const {
  if (reference_frames < 1 || reference_frames > 100) throw Error("colour adaptation: reference_frames must be 1..100");
  if (min_markers < 1) throw Error("colour adaptation: min_markers must be >= 1");
  if (!(smoothing > 0 && smoothing <= 1)) throw Error("colour adaptation: smoothing must be in (0, 1]");
  if (!(max_brightness >= 1 && max_brightness <= 10)) throw Error("colour adaptation: max_brightness must be 1..10");
  if (!(max_chroma >= 0 && max_chroma < 0.5)) throw Error("colour adaptation: max_chroma must be in [0, 0.5)");
  if (!(rebake_change > 0 && rebake_change < 1)) throw Error("colour adaptation: rebake_change must be in (0, 1)");
  if (min_rebake_interval < 1) throw Error("colour adaptation: min_rebake_interval must be >= 1");
}

nlohmann::json ColourAdaptationOptions::ToJson() const {
  return {{"enabled", enabled},
          {"reference_frames", reference_frames},
          {"min_markers", min_markers},
          {"smoothing", smoothing},
          {"max_brightness", max_brightness},
          {"max_chroma", max_chroma},
          {"rebake_change", rebake_change},
          {"min_rebake_interval", min_rebake_interval}};
}

ColourAdaptationOptions ColourAdaptationOptions::FromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw Error(source + ": colour adaptation options must be a JSON object");
  ColourAdaptationOptions o;
  try {
    o.enabled = j.value("enabled", o.enabled);
    o.reference_frames = j.value("reference_frames", o.reference_frames);
    o.min_markers = j.value("min_markers", o.min_markers);
    o.smoothing = j.value("smoothing", o.smoothing);
    o.max_brightness = j.value("max_brightness", o.max_brightness);
    o.max_chroma = j.value("max_chroma", o.max_chroma);
    o.rebake_change = j.value("rebake_change", o.rebake_change);
    o.min_rebake_interval = j.value("min_rebake_interval", o.min_rebake_interval);
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": malformed colour adaptation options (" + e.what() + ")");
  }
  try {
    o.Check();
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
  return o;
}

ColourAdaptation::ColourAdaptation(int markers, ColourAdaptationOptions options) : options_(options) {
  if (markers < 0) throw Error("colour adaptation: negative marker count");
  options_.Check();
  reference_.assign(static_cast<size_t>(markers) * 2, Reference{});
}

bool ColourAdaptation::Update(const std::vector<ColourSample>& samples) {
  used_ = 0;
  if (!options_.enabled) return false;
  ++since_bake_;
  const int markers = static_cast<int>(reference_.size() / 2);
  std::vector<double> brightness, share[3];
  std::vector<char> marker_used(markers, 0);
  for (const ColourSample& s : samples) {
    if (s.marker < 0 || s.marker >= markers || (s.view != 0 && s.view != 1)) continue;
    if (!Usable(s.marker_bgr) || !Usable(s.background_bgr)) continue;
    Reference& ref = reference_[static_cast<size_t>(s.marker) * 2 + s.view];
    const Eigen::Vector3d marker = s.marker_bgr.cast<double>(), background = s.background_bgr.cast<double>();
    if (ref.frames < options_.reference_frames) {
      // The reference, under the light the predicate is baked for now (so later markers agree).
      const double w = 1.0 / (ref.frames + 1);
      ref.marker = (1 - w) * ref.marker + w * marker.cwiseQuotient(gain_);
      ref.background = (1 - w) * ref.background + w * background.cwiseQuotient(gain_);
      ++ref.frames;
      continue;
    }
    for (const auto& [now, then] : {std::pair{marker, ref.marker}, std::pair{background, ref.background}}) {
      const Eigen::Vector3d ratio = now.cwiseQuotient(then);
      const double mean = ratio.mean();
      if (!(mean > 0)) continue;
      brightness.push_back(mean);  // the light's brightness x this marker's change of shading
      for (int k = 0; k < 3; ++k) share[k].push_back(ratio[k] / mean);  // shading cancels
    }
    marker_used[s.marker] = 1;
    ++used_;
  }
  int distinct = 0;
  for (char u : marker_used) distinct += u;
  if (distinct < options_.min_markers || brightness.empty()) {
    used_ = 0;
    return false;  // too little evidence: the light stays where it was
  }
  const double b = std::clamp(Median(&brightness), 1 / options_.max_brightness, options_.max_brightness);
  Eigen::Vector3d estimate;
  for (int k = 0; k < 3; ++k)
    estimate[k] = b * std::clamp(Median(&share[k]), 1 - options_.max_chroma, 1 + options_.max_chroma);
  for (int k = 0; k < 3; ++k)
    gain_[k] = std::exp((1 - options_.smoothing) * std::log(gain_[k]) + options_.smoothing * std::log(estimate[k]));
  double change = 0;
  for (int k = 0; k < 3; ++k) change = std::max(change, std::abs(gain_[k] / baked_[k] - 1));
  return change > options_.rebake_change && since_bake_ >= options_.min_rebake_interval;
}

void ColourAdaptation::MarkBaked() {
  baked_ = gain_;
  since_bake_ = 0;
}

}  // namespace facecap
