// The latest tracked markers, as the Track step publishes them (on the UI thread, once per
// tracked frame) for the Map and Perform steps.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace facecap::session {

struct TrackedMarkers {
  std::vector<std::string> names;  // layout order
  std::vector<bool> anchors;
  int64_t frame_index = -1;                                          // -1: nothing tracked yet
  double time_s = 0;                                                 // capture time on the source's clock
  double capture_time_s = std::numeric_limits<double>::quiet_NaN();  // ... on the host's steady clock; NaN unknown
  std::vector<std::optional<Eigen::Vector3d>> in_camera_mm;          // left camera frame; nullopt = lost
  std::vector<std::optional<Eigen::Vector3d>> in_head_mm;            // head frame (needs the neutral)
  std::vector<Eigen::Vector3d> neutral_in_head_mm;                   // empty until the neutral is captured
  bool HasNeutral() const { return !neutral_in_head_mm.empty(); }
};

}  // namespace facecap::session
