#include "app/studio/capture_target_source.h"

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "facecap/calib/synthetic_views.h"
#include "facecap/core/error.h"

namespace facecap::app {
namespace {

// A studio-wall backdrop: a soft vertical gradient with a darker floor band.
cv::Mat MakeBackdrop(int width, int height) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    const double t = static_cast<double>(y) / height;
    const cv::Vec3b c = t < 0.78 ? cv::Vec3b(static_cast<uchar>(96 - 30 * t), static_cast<uchar>(92 - 28 * t),
                                             static_cast<uchar>(86 - 24 * t))
                                 : cv::Vec3b(48, 52, 58);
    for (int x = 0; x < width; ++x) image.at<cv::Vec3b>(y, x) = c;
  }
  return image;
}

}  // namespace

SyntheticTargetSource::SyntheticTargetSource(SyntheticTargetOptions options, PlaybackOptions playback)
    : PlaybackSource(playback), options_(std::move(options)) {
  if (options_.poses < 2 || options_.hold_frames < 1 || options_.move_frames < 0 || options_.rate_hz <= 0)
    throw Error("synthetic target: need >= 2 poses, >= 1 hold frame, >= 0 move frames and a positive rate");
  target_ = ParseTargetSpec(options_.target_spec);
  rig_ = MakeVirtualRig();
  calib::TargetPoseOptions pose_options;
  pose_options.min_distance_mm = options_.min_distance_mm;
  pose_options.max_distance_mm = options_.max_distance_mm;
  pose_options.max_tilt_rad = 0.5;
  pose_options.max_roll_rad = 0.6;
  pose_options.margin_px = 20;
  poses_ = calib::RandomTargetPoses(rig_.rig, target_, options_.poses, options_.seed, pose_options);
  background_ = MakeBackdrop(rig_.rig.left.width_px, rig_.rig.left.height_px);
}

SourceStatus SyntheticTargetSource::Open() {
  MarkOpen();
  return SourceStatus::Ok();
}

SourceInfo SyntheticTargetSource::Info() const {
  SourceInfo info;
  info.kind = SourceKind::kSynthetic;
  info.description = "synthetic target " + target_.spec + " (" + std::to_string(options_.poses) +
                     " poses, seed " + std::to_string(options_.seed) + ")";
  info.width_px = rig_.rig.left.width_px;
  info.height_px = rig_.rig.left.height_px;
  info.rate_hz = options_.rate_hz;
  info.frame_count = FrameCount();
  return info;
}

int64_t SyntheticTargetSource::FrameCount() const {
  return static_cast<int64_t>(options_.poses) * (options_.hold_frames + options_.move_frames);
}

Rigid3d SyntheticTargetSource::TargetPoseAt(int64_t index) const {
  const int64_t period = options_.hold_frames + options_.move_frames;
  const int64_t k = (index / period) % options_.poses;
  const int64_t phase = index % period;
  const Rigid3d& a = poses_[k];
  if (phase < options_.hold_frames) return a;
  const Rigid3d& b = poses_[(k + 1) % options_.poses];
  double s = static_cast<double>(phase - options_.hold_frames + 1) / (options_.move_frames + 1);
  s = s * s * (3 - 2 * s);  // ease in and out
  const Eigen::Quaterniond qa(a.R), qb(b.R);
  Rigid3d pose;
  pose.R = qa.slerp(s, qb).toRotationMatrix();
  pose.t_mm = (1 - s) * a.t_mm + s * b.t_mm;
  return pose;
}

SourceStatus SyntheticTargetSource::LoadFrame(int64_t index, StereoFrame* frame) {
  try {
    const Rigid3d left_from_target = TargetPoseAt(index);
    const Rigid3d right_from_target = rig_.rig.right_from_left * left_from_target;
    capture::TargetRenderOptions render;
    render.supersample = 3;
    render.blur_sigma_px = options_.blur_sigma_px;
    render.noise_sigma = options_.noise_sigma;
    frame->left = background_.clone();
    frame->right = background_.clone();
    render.noise_seed = options_.seed * 1000003 + static_cast<uint64_t>(index) * 2;
    capture::RenderTargetInto(target_, rig_.rig.left, left_from_target, frame->left, render);
    render.noise_seed += 1;
    capture::RenderTargetInto(target_, rig_.rig.right, right_from_target, frame->right, render);
    frame->index = index;
    frame->left_time_s = frame->right_time_s = FrameTimeS(index);
  } catch (const std::exception& e) {
    return SourceStatus::Make(SourceStatus::Code::kInvalidInput, e.what());
  }
  return SourceStatus::Ok();
}

}  // namespace facecap::app
