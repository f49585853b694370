// A memo of one frame's stereo-pair computations (issue 11, speed): the tracker checks and
// triangulates the same blob pairs more than once a frame (the 3D assignment triangulates every
// labelled and every other epipolar pair; the frame's measurements triangulate the labels it kept,
// which are among them). TriangulateStereo and EpipolarDistancePx are pure functions of the rig,
// the two pixels and the options, so a result looked up by those inputs, compared bit for bit,
// is the very result a second call would return: the memo changes no output, only the time. The
// same holds one level down: each distinct pixel is undistorted once (an iterative inversion of the
// lens model) and the rig's fundamental matrix computed once, then fed to the very functions
// TriangulateStereo and EpipolarDistancePx feed them to.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "facecap/core/camera.h"
#include "facecap/tracking/triangulation.h"

namespace facecap {

class StereoPairMemo {
 public:
  // Forgets every result (call once a frame, and whenever the rig may have changed).
  void Clear();
  // TriangulateStereo(rig, left_px, right_px, options), computed once per distinct input.
  std::optional<StereoPoint> Triangulate(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                         const Eigen::Vector2d& right_px, const TriangulationOptions& options);
  // EpipolarDistancePx(rig, left_px, right_px), computed once per distinct input.
  double EpipolarDistance(const StereoRig& rig, const Eigen::Vector2d& left_px, const Eigen::Vector2d& right_px);
  int computed() const { return computed_; }  // calls that were not found in the memo (tests)

 private:
  struct Triangulated {
    Eigen::Vector2d l, r;
    TriangulationOptions options;
    std::optional<StereoPoint> point;
  };
  struct Undistorted {
    int view;  // 0 left, 1 right
    Eigen::Vector2d px, undistorted_px;
  };
  struct Epipolar {
    Eigen::Vector2d l, r;
    double distance_px;
  };
  void UseRig(const StereoRig& rig);
  // CameraIntrinsics::UndistortPixel of the rig's camera `view`, once per distinct pixel.
  Eigen::Vector2d UndistortedPixel(int view, const Eigen::Vector2d& px);

  const StereoRig* rig_ = nullptr;  // the rig the results are for (the memo is cleared for another)
  std::vector<Triangulated> triangulated_;
  std::vector<Epipolar> epipolar_;
  std::vector<Undistorted> undistorted_;
  std::optional<Eigen::Matrix3d> fundamental_;  // rig_->Fundamental()
  int computed_ = 0;
};

}  // namespace facecap
