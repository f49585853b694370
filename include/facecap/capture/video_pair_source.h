// Two video files (anything OpenCV's FFmpeg backend reads) played as one stereo source. Frame i
// of the left file pairs with frame i of the right; timestamps are the decoder's positions.
#pragma once

#include <opencv2/videoio.hpp>
#include <string>

#include "facecap/capture/playback_source.h"

namespace facecap {

class VideoPairSource : public PlaybackSource {
 public:
  VideoPairSource(std::string left_path, std::string right_path, PlaybackOptions options = {});

  // kUnavailable when a file cannot be opened; kInvalidInput when the two differ in size.
  SourceStatus Open() override;
  SourceInfo Info() const override;

 protected:
  int64_t FrameCount() const override { return frame_count_; }
  SourceStatus LoadFrame(int64_t index, StereoFrame* frame) override;
  double FrameTimeS(int64_t index) const override;

 private:
  std::string left_path_, right_path_;
  cv::VideoCapture left_, right_;
  int64_t frame_count_ = 0;
  int64_t decoder_next_ = 0;  // the frame the decoders will return next
  double rate_hz_ = 0;
  int width_px_ = 0, height_px_ = 0;
};

}  // namespace facecap
