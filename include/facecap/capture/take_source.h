// Plays back a take folder (take_format.h) as a stereo source, including one cut short by a
// crash: it holds every frame with a complete timestamps line and both images on disk.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "facecap/capture/playback_source.h"
#include "facecap/capture/take_format.h"

namespace facecap {

class TakeSource : public PlaybackSource {
 public:
  explicit TakeSource(std::string take_dir, PlaybackOptions options = {});

  // Reads take.json and timestamps.csv. A malformed take.json is kInvalidInput with the message
  // naming the field; frames whose images are missing (a crash) are cut from the end.
  SourceStatus Open() override;
  SourceInfo Info() const override;

  const TakeMetadata& metadata() const { return metadata_; }
  const std::vector<TakeTimestamp>& timestamps() const { return timestamps_; }
  // The frame's truth JSON (synthetic takes); nullopt when the take has none for it;
  // throws facecap::Error when the truth file is not valid JSON.
  std::optional<nlohmann::json> Truth(int64_t index) const;

 protected:
  int64_t FrameCount() const override { return static_cast<int64_t>(timestamps_.size()); }
  SourceStatus LoadFrame(int64_t index, StereoFrame* frame) override;
  double FrameTimeS(int64_t index) const override { return timestamps_[index].left_time_s; }

 private:
  std::string dir_;
  TakeMetadata metadata_;
  std::vector<TakeTimestamp> timestamps_;
};

}  // namespace facecap
