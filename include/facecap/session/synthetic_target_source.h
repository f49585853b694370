// A demonstration source for the Calibrate wizard with no cameras: the synthetic subject's virtual
// rig looking at a printed planar target that moves through random known poses, holding each one
// still for a while (so "steady" automatic capture triggers) and gliding to the next.
#pragma once

#include <memory>
#include <vector>

#include "facecap/capture/playback_source.h"
#include "facecap/capture/synthetic_subject.h"
#include "facecap/capture/target_renderer.h"
#include "facecap/core/camera.h"
#include "facecap/core/planar_target.h"

namespace facecap::session {

struct SyntheticTargetOptions {
  std::string target_spec = "circles30";  // ParseTargetSpec
  int poses = 24;                         // distinct poses, visited in a loop
  int hold_frames = 10;                   // frames each pose is held still
  int move_frames = 6;                    // frames of the glide between poses
  uint64_t seed = 1;
  double rate_hz = 15;       // recorded rate (the CPU renderer's pace)
  double noise_sigma = 2.0;  // grey levels
  double blur_sigma_px = 0.5;
  double min_distance_mm = 450, max_distance_mm = 850;
};

// Frame i shows the target at TargetPoseAt(i). Seekable and loopable like every finite source.
class SyntheticTargetSource : public PlaybackSource {
 public:
  // Throws facecap::Error for a malformed target spec or options that admit no pose.
  explicit SyntheticTargetSource(SyntheticTargetOptions options, PlaybackOptions playback = {});

  SourceStatus Open() override;
  SourceInfo Info() const override;
  const StereoRig& rig() const { return rig_.rig; }
  const PlanarTarget& target() const { return target_; }
  // left_from_target at frame `index` (held poses exactly, glides interpolated).
  Rigid3d TargetPoseAt(int64_t index) const;

 protected:
  int64_t FrameCount() const override;
  SourceStatus LoadFrame(int64_t index, StereoFrame* frame) override;
  double FrameTimeS(int64_t index) const override { return static_cast<double>(index) / options_.rate_hz; }

 private:
  SyntheticTargetOptions options_;
  PlanarTarget target_;
  VirtualRig rig_;
  std::vector<Rigid3d> poses_;  // left_from_target
  cv::Mat background_;          // grey backdrop behind the sheet
  int64_t cached_pose_ = -1;    // the held pose whose noise-free renders are in cached_
  cv::Mat cached_[2];
};

}  // namespace facecap::session
