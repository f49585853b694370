// The synthetic subject as a StereoSource: frame i is rendered on demand (seekable, loops,
// recorded rate = rate_hz). The truth of the last frame read is kept for recorders and tests.
#pragma once

#include <memory>

#include "facecap/capture/playback_source.h"
#include "facecap/capture/synthetic_subject.h"

namespace facecap {

class SyntheticSource : public PlaybackSource {
 public:
  // `frame_count` frames (>= 1). Throws facecap::Error for a null subject or frame_count < 1.
  SyntheticSource(std::shared_ptr<const SyntheticSubject> subject, int64_t frame_count, PlaybackOptions options = {});

  SourceStatus Open() override;
  SourceInfo Info() const override;
  // Truth of the frame last returned by Read (frame -1 before the first Read).
  const SyntheticTruth& LastTruth() const { return last_truth_; }
  const SyntheticSubject& subject() const { return *subject_; }

 protected:
  int64_t FrameCount() const override { return frame_count_; }
  SourceStatus LoadFrame(int64_t index, StereoFrame* frame) override;
  double FrameTimeS(int64_t index) const override { return static_cast<double>(index) / subject_->options().rate_hz; }

 private:
  std::shared_ptr<const SyntheticSubject> subject_;
  int64_t frame_count_;
  SyntheticTruth last_truth_;
};

}  // namespace facecap
