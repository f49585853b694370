#include "facecap/session/synthetic_target_source.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <opencv2/imgproc.hpp>

#include "facecap/calib/synthetic_views.h"
#include "facecap/core/error.h"

namespace facecap::session {
namespace {

// A studio-wall backdrop (grey): a soft vertical gradient with a darker floor band.
cv::Mat MakeBackdrop(int width, int height) {
  cv::Mat image(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y) {
    const double t = static_cast<double>(y) / height;
    image.row(y).setTo(t < 0.78 ? 100 - 34 * t : 52);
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
  // Candidates, then a greedy farthest-point choice (by the left image of the sheet's corners) so
  // that consecutive held poses are distinct views for the wizard.
  const std::vector<Rigid3d> candidates =
      calib::RandomTargetPoses(rig_.rig, target_, options_.poses * 6, options_.seed, pose_options);
  const Eigen::Vector2d o = target_.sheet_origin_mm;
  const Eigen::Vector3d corners[4] = {{o.x(), o.y(), 0},
                                      {o.x() + target_.width_mm, o.y(), 0},
                                      {o.x(), o.y() + target_.height_mm, 0},
                                      {o.x() + target_.width_mm, o.y() + target_.height_mm, 0}};
  auto image_of = [&](const Rigid3d& pose) {
    std::array<Eigen::Vector2d, 4> px;
    for (int i = 0; i < 4; ++i) px[i] = rig_.rig.left.Project(pose * corners[i]).value_or(Eigen::Vector2d::Zero());
    return px;
  };
  std::vector<std::array<Eigen::Vector2d, 4>> images;
  for (const Rigid3d& c : candidates) images.push_back(image_of(c));
  auto distance = [&](size_t a, size_t b) {
    double d = 0;
    for (int i = 0; i < 4; ++i) d += (images[a][i] - images[b][i]).norm();
    return d / 4;
  };
  std::vector<size_t> chosen = {0};
  std::vector<double> nearest(candidates.size(), 1e18);
  while (static_cast<int>(chosen.size()) < options_.poses) {
    size_t best = 0;
    for (size_t i = 0; i < candidates.size(); ++i) {
      nearest[i] = std::min(nearest[i], distance(i, chosen.back()));
      if (nearest[i] > nearest[best]) best = i;
    }
    chosen.push_back(best);
  }
  for (size_t i : chosen) poses_.push_back(candidates[i]);
  background_ = MakeBackdrop(rig_.rig.left.width_px, rig_.rig.left.height_px);
}

SourceStatus SyntheticTargetSource::Open() {
  MarkOpen();
  return SourceStatus::Ok();
}

SourceInfo SyntheticTargetSource::Info() const {
  SourceInfo info;
  info.kind = SourceKind::kSynthetic;
  info.description = "synthetic target " + target_.spec + " (" + std::to_string(options_.poses) + " poses, seed " +
                     std::to_string(options_.seed) + ")";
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
    render.supersample = 2;
    render.blur_sigma_px = options_.blur_sigma_px;
    // Rendered grey without noise (one plane to blur), cached while a pose is held; then sensor
    // noise per frame, then tinted like a warm-lit studio.
    const int64_t period = options_.hold_frames + options_.move_frames;
    const int64_t pose_key = index % period < options_.hold_frames ? (index / period) % options_.poses : -1;
    if (pose_key < 0 || pose_key != cached_pose_) {
      render.noise_sigma = 0;
      for (int c = 0; c < 2; ++c) {
        cached_[c] = background_.clone();
        capture::RenderTargetInto(target_, c == 0 ? rig_.rig.left : rig_.rig.right,
                                  c == 0 ? left_from_target : right_from_target, cached_[c], render);
      }
      cached_pose_ = pose_key;
    }
    cv::Mat grey[2];
    for (int c = 0; c < 2; ++c) {
      cv::Mat noise(cached_[c].size(), CV_32F);
      cv::RNG rng(options_.seed * 1000003 + static_cast<uint64_t>(index) * 2 + c);
      rng.fill(noise, cv::RNG::NORMAL, 0.0, options_.noise_sigma);
      cv::Mat sum;
      cached_[c].convertTo(sum, CV_32F);
      sum += noise;
      sum.convertTo(grey[c], CV_8U);
    }
    const cv::Matx33f tint(0.93f, 0, 0, 0, 0.98f, 0, 0, 0, 1.04f);  // B, G, R gains
    cv::Mat bgr[2];
    for (int c = 0; c < 2; ++c) {
      cv::cvtColor(grey[c], bgr[c], cv::COLOR_GRAY2BGR);
      cv::transform(bgr[c], bgr[c], tint);
    }
    frame->left = bgr[0];
    frame->right = bgr[1];
    frame->index = index;
    frame->left_time_s = frame->right_time_s = FrameTimeS(index);
  } catch (const std::exception& e) {
    return SourceStatus::Make(SourceStatus::Code::kInvalidInput, e.what());
  }
  return SourceStatus::Ok();
}

}  // namespace facecap::session
