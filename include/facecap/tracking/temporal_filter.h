// Temporal filters for 3D marker positions: the paper's mean over the last three frames (sec. 4)
// and the One Euro filter (Casiez, Roussel & Vogel 2012, "1 Euro Filter"): a first-order low-pass
// whose cutoff rises with speed, f_c = min_cutoff + beta * |dx/dt|, so jitter falls at rest and
// lag falls in motion.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace facecap {

enum class FilterKind { kNone, kMean3, kOneEuro };
const char* FilterKindName(FilterKind kind);            // "none", "mean3", "oneeuro"
FilterKind FilterKindFromName(const std::string& name);  // throws facecap::Error

// Filter choice and settings (saved with the setup file).
struct FilterSettings {
  FilterKind kind = FilterKind::kMean3;
  int mean_window = 3;              // frames in the moving mean (the paper: 3)
  double min_cutoff_hz = 1.0;       // One Euro: cutoff at rest
  double beta = 0.05;               // One Euro: cutoff gain per mm/s of speed
  double derivative_cutoff_hz = 1.0;
  void Check() const;               // throws facecap::Error when out of range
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

}  // namespace facecap
