// Two image sequences played as one stereo source. A pattern is either printf-style
// ("left/img_%04d.png", numbered from `first_number` until a file is missing) or a wildcard
// ("left/*.png", sorted by name). The i-th left image pairs with the i-th right image; the
// timestamps are index / rate_hz.
#pragma once

#include <string>
#include <vector>

#include "facecap/capture/playback_source.h"

namespace facecap {

// Expands a pattern into existing file paths, in order. Throws facecap::Error for a pattern with
// more than one %d conversion; an empty result is not an error.
std::vector<std::string> ExpandImagePattern(const std::string& pattern, int first_number = 0);

class ImageSequenceSource : public PlaybackSource {
 public:
  ImageSequenceSource(std::string left_pattern, std::string right_pattern, double rate_hz = 30.0,
                      PlaybackOptions options = {});

  // kUnavailable when a pattern matches nothing; kInvalidInput when the first images differ in size.
  // Unequal counts are truncated to the shorter sequence.
  SourceStatus Open() override;
  SourceInfo Info() const override;

 protected:
  int64_t FrameCount() const override { return static_cast<int64_t>(left_files_.size()); }
  SourceStatus LoadFrame(int64_t index, StereoFrame* frame) override;
  double FrameTimeS(int64_t index) const override { return static_cast<double>(index) / rate_hz_; }

 private:
  std::string left_pattern_, right_pattern_;
  double rate_hz_;
  std::vector<std::string> left_files_, right_files_;
  int width_px_ = 0, height_px_ = 0;
};

}  // namespace facecap
