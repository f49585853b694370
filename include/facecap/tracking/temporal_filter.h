// Temporal filters for 3D marker positions: the paper's mean over the last three frames (sec. 4)
// and the One Euro filter (Casiez, Roussel & Vogel 2012, "1 Euro Filter"): a first-order low-pass
// whose cutoff rises with speed, f_c = min_cutoff + beta * |dx/dt|, so jitter falls at rest and
// lag falls in motion. The tracker filters head-frame positions (divergences) and the head pose,
// never camera-frame positions that head motion moves (issue 11). "centred" is a zero-phase
// smoother for recorded takes (take_smoother.h); a live tracker passes its samples through.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "facecap/core/camera.h"

namespace facecap {

enum class FilterKind { kNone, kMean3, kOneEuro, kCentred };
const char* FilterKindName(FilterKind kind);             // "none", "mean3", "oneeuro", "centred"
FilterKind FilterKindFromName(const std::string& name);  // throws facecap::Error

// Filter choice and settings (saved with the setup file).
// The default is the live one (the studio, live capture): One Euro tuned for faces on head-frame
// positions (at rest the jitter is cut at ~2-3 Hz; a smile at 30 mm/s opens it to ~30 Hz, 5 ms lag).
// `facecap track` on a recorded take defaults to kCentred.
struct FilterSettings {
  FilterKind kind = FilterKind::kOneEuro;
  int mean_window = 3;         // frames in the moving mean (the paper: 3)
  double min_cutoff_hz = 1.5;  // One Euro: cutoff at rest
  double beta = 1.0;           // One Euro: cutoff gain per mm/s of speed
  double derivative_cutoff_hz = 1.0;
  int centred_half_window = 3;  // centred: frames each side of the local quadratic fit (1..15)
  void Check() const;           // throws facecap::Error when out of range
  nlohmann::json ToJson() const;
  static FilterSettings FromJson(const nlohmann::json& json, const std::string& source);
};

// Filters one 3D trajectory. Reset() when the marker is lost so stale samples are not averaged in.
class PointFilter {
 public:
  explicit PointFilter(FilterSettings settings = {});
  // Feeds one sample at time t_s (seconds, increasing) and returns the filtered position.
  // A time that does not increase resets the filter (throws nothing).
  Eigen::Vector3d Update(const Eigen::Vector3d& x_mm, double t_s);
  void Reset();
  const FilterSettings& settings() const { return settings_; }

 private:
  FilterSettings settings_;
  std::deque<Eigen::Vector3d> window_;
  bool has_state_ = false;
  Eigen::Vector3d x_hat_{0, 0, 0}, dx_hat_{0, 0, 0};
  double last_t_s_ = 0;
};

// Filters a rigid pose (the head frame) with the same settings: translation as a point, rotation
// as the rotation vector from the filtered rotation to the new one (One Euro on its rate; the
// mean of a window is the mean rotation vector about the newest sample). kNone / kCentred pass
// the pose through.
class PoseFilter {
 public:
  explicit PoseFilter(FilterSettings settings = {});
  Rigid3d Update(const Rigid3d& pose, double t_s);
  void Reset();

 private:
  FilterSettings settings_;
  PointFilter translation_;
  std::deque<Eigen::Matrix3d> window_;
  bool has_state_ = false;
  Eigen::Matrix3d R_hat_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d rate_hat_{0, 0, 0};
  double last_t_s_ = 0;
};

}  // namespace facecap
