// Marker trajectories as the file writers see them: labels, rate, and per frame and marker a
// position (mm) with a residual (the tracker's reprojection error, px; 0 = carried/filled; gap = none).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "facecap/tracking/marker_tracker.h"

namespace facecap {

struct MarkerTrajectories {
  std::vector<std::string> labels;
  double rate_hz = 30;
  int64_t first_frame = 1;  // 1-based frame number of frames[0] (C3D and TRC count from 1)
  struct Sample {
    std::optional<Eigen::Vector3d> position_mm;  // nullopt = gap
    double residual = -1;                        // >0 measured, 0 carried, -1 gap
  };
  std::vector<std::vector<Sample>> frames;  // frames x labels

  int frame_count() const { return static_cast<int>(frames.size()); }
  // Throws facecap::Error for no labels, duplicate/empty labels, rows of the wrong length,
  // non-finite positions or a non-positive rate.
  void Validate(const std::string& where) const;
};

enum class TrajectoryFrame { kLeftCamera, kHead };

// From tracker output: tracked -> position and reprojection error (at least 1e-3), carried ->
// position and residual 0, lost -> gap. In the head frame, markers without a head-frame position
// are gaps.
MarkerTrajectories TrajectoriesFromTrackedFrames(const std::vector<std::string>& labels,
                                                 const std::vector<TrackedFrame>& frames, double rate_hz,
                                                 TrajectoryFrame frame = TrajectoryFrame::kLeftCamera);

}  // namespace facecap
