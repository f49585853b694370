// Light adaptation of the colour predicate (issue 11, "light that changes"): automatic exposure, a
// cloud or a lamp changes the light over a take, and the stickers' and the skin's colours change
// with it. Von Kries' diagonal model (von Kries 1902; Finlayson et al. 1994): the light is a gain
// per channel. It is estimated from the markers the tracker is sure of (tracked in both views,
// whole blobs): each one's interior colour and the skin around it, against their own colours in
// the first frames it was seen (its reference), chromaticity (free of shading) and brightness
// apart, as medians over the markers; the predicate is then re-baked for that light
// (ColourPredicate::UnderLight). Nothing is learned as a new sticker colour, so the predicate
// cannot drift onto skin; the correction is bounded (brightness, and each channel's share of the
// light) and moves only on evidence from enough markers.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace facecap {

struct ColourAdaptationOptions {
  bool enabled = true;
  int reference_frames = 5;     // frames averaged into each marker's reference colours
  int min_markers = 4;          // confident markers needed to update the light estimate
  double smoothing = 0.5;       // weight of a frame's estimate (exponential smoothing of log gains)
  double max_brightness = 2.5;  // brightness gain bounded to [1 / this, this]
  double max_chroma = 0.25;     // each channel's gain within [1 - this, 1 + this] x the brightness
  double rebake_change = 0.03;  // re-bake the predicate when a channel's gain moved this much ...
  int min_rebake_interval = 3;  // ... at most every this many frames
  void Check() const;           // throws facecap::Error naming the bad field
  nlohmann::json ToJson() const;
  static ColourAdaptationOptions FromJson(const nlohmann::json& json, const std::string& source);
};

// One confident marker in one view: its interior's mean colour and the background's under it.
struct ColourSample {
  int marker = 0;  // layout index
  int view = 0;    // 0 left, 1 right
  Eigen::Vector3f marker_bgr{0, 0, 0}, background_bgr{0, 0, 0};
};

class ColourAdaptation {
 public:
  // Throws facecap::Error for a negative marker count or invalid options.
  explicit ColourAdaptation(int markers = 0, ColourAdaptationOptions options = {});

  // One frame's samples (samples naming a marker outside [0, markers) or a view other than 0/1
  // are ignored). Returns true when the predicate should be re-baked for light_gain_bgr().
  bool Update(const std::vector<ColourSample>& samples);
  void MarkBaked();  // the caller re-baked the predicate for light_gain_bgr()

  // Estimated light against the references' (smoothed, bounded); {1, 1, 1} until known.
  const Eigen::Vector3d& light_gain_bgr() const { return gain_; }
  const Eigen::Vector3d& baked_gain_bgr() const { return baked_; }
  int samples_used() const { return used_; }  // samples behind the last frame's estimate (0: kept)
  const ColourAdaptationOptions& options() const { return options_; }

 private:
  struct Reference {
    Eigen::Vector3d marker{0, 0, 0}, background{0, 0, 0};  // under the references' light
    int frames = 0;
  };
  ColourAdaptationOptions options_;
  std::vector<Reference> reference_;  // [marker * 2 + view]
  Eigen::Vector3d gain_{1, 1, 1}, baked_{1, 1, 1};
  int used_ = 0, since_bake_ = 0;
};

}  // namespace facecap
