// A live source without cameras: stereo frames held in memory (rendered by the synthetic subject,
// or loaded), delivered by a clock thread at rate_hz in wall time through the same hand-over as
// the webcams (LivePairQueue), so whoever reads it meets a camera's constraints: it never waits for
// its reader, and pairs the reader does not take in time are dropped and counted (issue 15: the
// live 30 fps recording test, and benchmarks of the live path on machines without cameras).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "facecap/capture/live_pair_queue.h"
#include "facecap/capture/stereo_source.h"

namespace facecap {

struct ClockedSourceOptions {
  double rate_hz = 30;           // ticks per second of wall time
  int64_t frame_limit = -1;      // ticks before the stream ends (kEndOfStream); -1 = until Stop
  size_t max_waiting_pairs = 8;  // pairs that may wait for the reader (a driver's buffer ring)
  std::string description = "clocked frames in memory";
  void Check() const;  // throws facecap::Error naming the bad option
};

// Frame k of the stream is frames[k % frames.size()] (a fresh copy, as a camera fills a new
// buffer), stamped with the time of its tick (steady clock, seconds: start + k / rate_hz, the
// exposure, not the moment it was handed over) on both sides.
// A late clock (a loaded machine) delivers the ticks it missed at once, like a driver's queue:
// ticks are never skipped, so produced() counts what a camera would have sent.
class ClockedSource : public StereoSource {
 public:
  // Throws facecap::Error when `frames` is empty, a frame is invalid, or sizes differ.
  ClockedSource(std::vector<StereoFrame> frames, ClockedSourceOptions options = {});
  ~ClockedSource() override;  // Stop()s

  SourceStatus Open() override;
  SourceStatus Start() override;  // starts the clock (the first tick at once)
  SourceStatus Stop() override;
  // The next pair; kTimeout after timeout_s; kEndOfStream after frame_limit ticks were read.
  SourceStatus Read(StereoFrame* frame, double timeout_s = 1.0) override;
  SourceInfo Info() const override;
  SourceCounters Counters() const override;

  int64_t produced() const { return produced_; }  // ticks since Start (frames "the cameras" sent)
  // The latest a tick was handed over after its time (s): beyond max_waiting_pairs periods, the
  // machine starved this process itself (no reader could have kept up, with cameras neither).
  double max_late_s() const { return max_late_s_; }

 private:
  void Tick();

  std::vector<StereoFrame> frames_;
  ClockedSourceOptions options_;
  bool open_ = false;
  std::atomic<bool> running_{false};
  std::atomic<int64_t> produced_{0};
  std::atomic<double> max_late_s_{0};
  std::thread clock_;
  LivePairQueue pairs_;
};

}  // namespace facecap
