// Synthetic calibration scenes with known truth, for tests, benchmarks and the synthetic subject:
// the project's reference stereo rig and random target poses that both cameras see fully.
#pragma once

#include <cstdint>
#include <vector>

#include "facecap/core/camera.h"
#include "facecap/core/planar_target.h"

namespace facecap::calib {

// The reference rig: 640x480, fx ~ fy ~ 800 px, baseline 120 mm along +x, 5 deg of vergence (the
// right camera turned towards the left one's axis), small radial distortion; both cameras differ a
// little so a calibration cannot pass by symmetry. World = left camera frame, mm.
StereoRig ReferenceStereoRig();

struct TargetPoseOptions {
  double min_distance_mm = 450, max_distance_mm = 900;  // target centre from the left camera
  double max_tilt_rad = 0.6;                            // target normal vs the viewing direction
  double max_roll_rad = 3.14159;                        // in-plane rotation
  double margin_px = 12;                                // every sheet corner this far inside both images
  void Check() const;                                   // throws facecap::Error when out of range
};

// `count` poses left_from_target (target frame: plane z = 0, mm) at which the whole sheet of
// `target` is inside both images of `rig` with the printed side facing both cameras. Deterministic
// for a seed. Throws facecap::Error if the options admit no such pose (after many tries).
std::vector<Rigid3d> RandomTargetPoses(const StereoRig& rig, const PlanarTarget& target, int count, uint64_t seed,
                                       const TargetPoseOptions& options = {});

// True when every corner of the target's sheet projects inside `camera` with `margin_px` and the
// printed side faces it.
bool SheetFullyVisible(const CameraIntrinsics& camera, const Rigid3d& camera_from_target, const PlanarTarget& target,
                       double margin_px);

}  // namespace facecap::calib
