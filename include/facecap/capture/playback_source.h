// The common half of every finite source (takes, video pairs, image sequences, the synthetic
// subject): seek, loop, and play at the recorded rate or as fast as possible.
#pragma once

#include <chrono>
#include <cstdint>

#include "facecap/capture/stereo_source.h"

namespace facecap {

enum class PlaybackRate { kAsFastAsPossible, kRecorded };

struct PlaybackOptions {
  bool loop = false;  // wrap to frame 0 instead of ending
  PlaybackRate rate = PlaybackRate::kAsFastAsPossible;
};

// Implements Start/Stop/Read/Seek over LoadFrame. When looping, timestamps keep increasing
// (each pass adds the take's duration plus one frame period) while frame.index is the position
// in the source, so truth files can be looked up by index. A frame LoadFrame cannot load is
// skipped: Read returns its error, and the next Read delivers the frame after it.
class PlaybackSource : public StereoSource {
 public:
  explicit PlaybackSource(PlaybackOptions options) : options_(options) {}

  SourceStatus Start() override;
  SourceStatus Stop() override;
  SourceStatus Read(StereoFrame* frame, double timeout_s = 1.0) override;
  bool CanSeek() const override { return true; }
  SourceStatus Seek(int64_t index) override;

  int64_t Position() const { return next_index_; }
  const PlaybackOptions& options() const { return options_; }
  void set_options(const PlaybackOptions& options) { options_ = options; }

 protected:
  // Frames in the source; valid after a successful Open.
  virtual int64_t FrameCount() const = 0;
  // Loads frame `index` (0 <= index < FrameCount()) with its recorded timestamps.
  virtual SourceStatus LoadFrame(int64_t index, StereoFrame* frame) = 0;
  // Recorded left timestamp of frame `index`, without loading it (for loop offsets).
  virtual double FrameTimeS(int64_t index) const = 0;
  // Called by Open implementations on success.
  void MarkOpen() { open_ = true; }
  bool IsOpen() const { return open_; }

 private:
  PlaybackOptions options_;
  bool open_ = false;
  bool started_ = false;
  int64_t next_index_ = 0;
  int64_t pass_ = 0;
  double pace_source_t0_s_ = 0;
  std::chrono::steady_clock::time_point pace_wall_t0_;
  bool pace_valid_ = false;
};

}  // namespace facecap
