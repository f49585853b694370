#include "facecap/capture/image_sequence_source.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "facecap/core/error.h"

namespace facecap {

using Code = SourceStatus::Code;

std::vector<std::string> ExpandImagePattern(const std::string& pattern, int first_number) {
  std::vector<std::string> files;
  const size_t percent = pattern.find('%');
  if (percent != std::string::npos) {
    if (pattern.find('%', percent + 1) != std::string::npos) {
      throw Error("image pattern '" + pattern + "' has more than one % conversion");
    }
    // Allow "%d" and "%0Nd" only.
    size_t k = percent + 1;
    while (k < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[k]))) ++k;
    if (k >= pattern.size() || pattern[k] != 'd') {
      throw Error("image pattern '" + pattern + "': only %d or %0Nd conversions are allowed");
    }
    for (int n = first_number;; ++n) {
      char buf[4096];
      std::snprintf(buf, sizeof buf, pattern.c_str(), n);
      if (!std::filesystem::exists(buf)) break;
      files.emplace_back(buf);
    }
    return files;
  }
  if (pattern.find_first_of("*?") != std::string::npos) {
    std::vector<cv::String> found;
    const std::filesystem::path p(pattern);
    const std::string folder = p.has_parent_path() ? p.parent_path().string() : ".";
    if (!std::filesystem::is_directory(folder)) return files;
    cv::glob(pattern, found, false);
    files.assign(found.begin(), found.end());
    std::sort(files.begin(), files.end());
    return files;
  }
  if (std::filesystem::exists(pattern)) files.push_back(pattern);
  return files;
}

ImageSequenceSource::ImageSequenceSource(std::string left_pattern, std::string right_pattern, double rate_hz,
                                         PlaybackOptions options)
    : PlaybackSource(options),
      left_pattern_(std::move(left_pattern)),
      right_pattern_(std::move(right_pattern)),
      rate_hz_(rate_hz) {}

SourceStatus ImageSequenceSource::Open() {
  if (!(rate_hz_ > 0)) return SourceStatus::Make(Code::kInvalidInput, "image sequence rate must be > 0 Hz");
  try {
    left_files_ = ExpandImagePattern(left_pattern_);
    right_files_ = ExpandImagePattern(right_pattern_);
  } catch (const Error& e) {
    return SourceStatus::Make(Code::kInvalidInput, e.what());
  }
  if (left_files_.empty()) return SourceStatus::Make(Code::kUnavailable, left_pattern_ + ": matches no images");
  if (right_files_.empty()) return SourceStatus::Make(Code::kUnavailable, right_pattern_ + ": matches no images");
  // A stereo take pairs image k of the left with image k of the right: with unequal counts the
  // pairing is unknown (a dropped frame shifts every later pair), so the take is refused.
  if (left_files_.size() != right_files_.size()) {
    return SourceStatus::Make(Code::kInvalidInput, left_pattern_ + " matches " + std::to_string(left_files_.size()) +
                                                       " images but " + right_pattern_ + " matches " +
                                                       std::to_string(right_files_.size()) +
                                                       " images: a stereo take needs one right image per left image");
  }
  const cv::Mat l = cv::imread(left_files_[0], cv::IMREAD_COLOR);
  const cv::Mat r = cv::imread(right_files_[0], cv::IMREAD_COLOR);
  if (l.empty()) return SourceStatus::Make(Code::kIoError, left_files_[0] + ": cannot read the image");
  if (r.empty()) return SourceStatus::Make(Code::kIoError, right_files_[0] + ": cannot read the image");
  if (l.size() != r.size()) {
    return SourceStatus::Make(Code::kInvalidInput,
                              "first images differ in size: " + left_files_[0] + " vs " + right_files_[0]);
  }
  if (l.cols < 16 || l.rows < 16) {
    return SourceStatus::Make(Code::kInvalidInput, left_files_[0] + ": the image is " + std::to_string(l.cols) + "x" +
                                                       std::to_string(l.rows) +
                                                       " px; a take needs at least 16 px a side");
  }
  width_px_ = l.cols;
  height_px_ = l.rows;
  MarkOpen();
  return SourceStatus::Ok();
}

SourceInfo ImageSequenceSource::Info() const {
  SourceInfo info;
  info.kind = SourceKind::kImageSequence;
  info.description = "images " + left_pattern_ + ", " + right_pattern_;
  info.width_px = width_px_;
  info.height_px = height_px_;
  info.rate_hz = rate_hz_;
  info.frame_count = FrameCount();
  return info;
}

SourceStatus ImageSequenceSource::LoadFrame(int64_t index, StereoFrame* frame) {
  const cv::Mat l = cv::imread(left_files_[index], cv::IMREAD_COLOR);
  const cv::Mat r = cv::imread(right_files_[index], cv::IMREAD_COLOR);
  if (l.empty()) return SourceStatus::Make(Code::kIoError, left_files_[index] + ": cannot read the image");
  if (r.empty()) return SourceStatus::Make(Code::kIoError, right_files_[index] + ": cannot read the image");
  if (l.cols != width_px_ || l.rows != height_px_ || r.size() != l.size()) {
    return SourceStatus::Make(Code::kInvalidInput,
                              left_files_[index] + " / " + right_files_[index] + ": size differs from the first frame");
  }
  frame->left = l;
  frame->right = r;
  frame->index = index;
  frame->left_time_s = frame->right_time_s = FrameTimeS(index);
  return SourceStatus::Ok();
}

}  // namespace facecap
