// Synthetic calibration views: a planar target (chessboard, circle grids, the paper's 30-circle
// Tsai target) in random, known poses in front of a stereo rig, rendered through both cameras by
// capture::RenderTarget, with the truth calibration needs (pose, projected feature points).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <vector>

#include "facecap/capture/stereo_frame.h"
#include "facecap/capture/target_renderer.h"
#include "facecap/core/camera.h"
#include "facecap/core/planar_target.h"

namespace facecap {

struct CalibrationViewOptions {
  int views = 12;
  uint64_t seed = 1;
  double min_distance_mm = 450, max_distance_mm = 850;  // target centre, along the rig axis
  double max_tilt_rad = 0.6;                            // about the target's x and y axes
  double max_roll_rad = 0.3;                            // about its normal
  double margin_px = 15;                                // every feature at least this far inside both images
  capture::TargetRenderOptions render;                  // supersampling, blur, noise (seeded per view)
  void Check() const;                                   // throws facecap::Error naming the bad option
};

struct CalibrationView {
  StereoFrame frame;                     // BGR images, index = view number
  Rigid3d left_from_target;              // target frame: plane z = 0, mm
  std::vector<Eigen::Vector2d> left_px;  // target.points_mm projected, distorted pixels
  std::vector<Eigen::Vector2d> right_px;
};

// Draws `options.views` poses (deterministic for the seed) whose features all lie inside both
// images, and renders them. `left_from_centre` is the rig-centre frame (poses are centred on the
// rig's axis; identity = the left camera's axis). Throws facecap::Error when no valid pose is found
// for a view within 500 tries (target too large for the images at these distances).
std::vector<CalibrationView> RenderCalibrationViews(const PlanarTarget& target, const StereoRig& rig,
                                                    const Rigid3d& left_from_centre,
                                                    const CalibrationViewOptions& options = {});

nlohmann::json CalibrationViewTruthToJson(const PlanarTarget& target, const CalibrationView& view);

}  // namespace facecap
