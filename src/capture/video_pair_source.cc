#include "facecap/capture/video_pair_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace facecap {

using Code = SourceStatus::Code;

VideoPairSource::VideoPairSource(std::string left_path, std::string right_path, PlaybackOptions options)
    : PlaybackSource(options), left_path_(std::move(left_path)), right_path_(std::move(right_path)) {}

SourceStatus VideoPairSource::Open() {
  for (const std::string* path : {&left_path_, &right_path_}) {
    if (!std::filesystem::exists(*path)) {
      return SourceStatus::Make(Code::kUnavailable, *path + ": no such video file");
    }
  }
  if (!left_.open(left_path_, cv::CAP_FFMPEG) && !left_.open(left_path_, cv::CAP_ANY)) {
    return SourceStatus::Make(Code::kUnavailable, left_path_ + ": cannot open the video");
  }
  if (!right_.open(right_path_, cv::CAP_FFMPEG) && !right_.open(right_path_, cv::CAP_ANY)) {
    return SourceStatus::Make(Code::kUnavailable, right_path_ + ": cannot open the video");
  }
  width_px_ = static_cast<int>(left_.get(cv::CAP_PROP_FRAME_WIDTH));
  height_px_ = static_cast<int>(left_.get(cv::CAP_PROP_FRAME_HEIGHT));
  const int rw = static_cast<int>(right_.get(cv::CAP_PROP_FRAME_WIDTH));
  const int rh = static_cast<int>(right_.get(cv::CAP_PROP_FRAME_HEIGHT));
  if (rw != width_px_ || rh != height_px_) {
    return SourceStatus::Make(Code::kInvalidInput, "videos differ in size: " + left_path_ + " is " +
                                                       std::to_string(width_px_) + "x" + std::to_string(height_px_) +
                                                       ", " + right_path_ + " is " + std::to_string(rw) + "x" +
                                                       std::to_string(rh));
  }
  rate_hz_ = left_.get(cv::CAP_PROP_FPS);
  if (!(rate_hz_ > 0) || !std::isfinite(rate_hz_)) rate_hz_ = 0;
  frame_count_ = std::min(static_cast<int64_t>(left_.get(cv::CAP_PROP_FRAME_COUNT)),
                          static_cast<int64_t>(right_.get(cv::CAP_PROP_FRAME_COUNT)));
  if (frame_count_ <= 0) {
    return SourceStatus::Make(Code::kInvalidInput, left_path_ + " / " + right_path_ + ": the videos report no frames");
  }
  decoder_next_ = 0;
  MarkOpen();
  return SourceStatus::Ok();
}

SourceInfo VideoPairSource::Info() const {
  SourceInfo info;
  info.kind = SourceKind::kVideoFiles;
  info.description = "videos " + left_path_ + ", " + right_path_;
  info.width_px = width_px_;
  info.height_px = height_px_;
  info.rate_hz = rate_hz_;
  info.frame_count = frame_count_;
  return info;
}

double VideoPairSource::FrameTimeS(int64_t index) const {
  return rate_hz_ > 0 ? static_cast<double>(index) / rate_hz_ : static_cast<double>(index);
}

SourceStatus VideoPairSource::LoadFrame(int64_t index, StereoFrame* frame) {
  if (index != decoder_next_) {
    left_.set(cv::CAP_PROP_POS_FRAMES, static_cast<double>(index));
    right_.set(cv::CAP_PROP_POS_FRAMES, static_cast<double>(index));
    decoder_next_ = index;
  }
  cv::Mat l, r;
  if (!left_.read(l)) {
    return SourceStatus::Make(Code::kEndOfStream, left_path_ + ": no frame " + std::to_string(index));
  }
  if (!right_.read(r)) {
    return SourceStatus::Make(Code::kEndOfStream, right_path_ + ": no frame " + std::to_string(index));
  }
  ++decoder_next_;
  if (l.type() != CV_8UC3 || r.type() != CV_8UC3) {
    return SourceStatus::Make(Code::kInvalidInput, "videos must decode to 8-bit BGR");
  }
  frame->left = l;
  frame->right = r;
  frame->index = index;
  frame->left_time_s = frame->right_time_s = FrameTimeS(index);
  return SourceStatus::Ok();
}

}  // namespace facecap
