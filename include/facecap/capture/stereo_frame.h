// One stereo frame as every capture source yields it, and the description of a source.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

namespace facecap {

// A synchronised pair of images. Timestamps are seconds on the source's clock (steady clock for
// live cameras, the recorded times for takes, frame / rate for the synthetic subject).
struct StereoFrame {
  cv::Mat left;               // CV_8UC3, BGR
  cv::Mat right;              // CV_8UC3, BGR, same size as left
  double left_time_s = 0.0;   // capture time of the left image
  double right_time_s = 0.0;  // capture time of the right image
  int64_t index = 0;          // frame number in the stream, from 0

  double SkewS() const { return right_time_s - left_time_s; }
  // True when both images are non-empty 8-bit BGR of the same size.
  bool IsValid() const;
  // Deep copy (cv::Mat copies share pixels otherwise).
  StereoFrame Clone() const;
};

enum class SourceKind { kSynthetic, kTake, kVideoFiles, kImageSequence, kUvc, kDc1394 };

const char* SourceKindName(SourceKind kind);  // "synthetic", "take", "video", "images", "uvc", "dc1394"
// Inverse of SourceKindName; throws facecap::Error naming the unknown kind.
SourceKind SourceKindFromName(const std::string& name);

// What a source produces: kind, a human-readable description (device names, paths), image size
// and nominal frame rate (0 when unknown, e.g. an image sequence without a rate).
struct SourceInfo {
  SourceKind kind = SourceKind::kSynthetic;
  std::string description;
  int width_px = 0;
  int height_px = 0;
  double rate_hz = 0.0;
  int64_t frame_count = -1;  // frames in a finite source; -1 for live or unknown
};

}  // namespace facecap
