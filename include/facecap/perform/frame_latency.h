// Latency bookkeeping for the live Perform step (issue 7: "latency from capture timestamp to
// display"): a frame's capture timestamp (StereoFrame::left_time_s, carried by tracking's
// TrackedFrame::time_s into PerformedFrame::capture_time_s) put on the host's steady clock, and
// a window of recent capture -> display latencies with their median and worst.
#pragma once

#include <cstddef>
#include <deque>

namespace facecap::perform {

// Now on the host's steady clock, seconds (the clock of live UVC timestamps).
double SteadyClockNowS();

// Maps a source's capture timestamps (s) onto the host's steady clock. Live cameras stamp frames
// on that clock already: a timestamp within same_clock_s of its arrival (and not ahead of it by
// more than a little) is taken as is. Other sources (takes, the synthetic subject, IIDC's wall
// clock) have a clock of their own: host = source + offset, with the offset the smallest
// (arrival - source) seen, i.e. the frame delivered soonest counts as delivered at once; a jump
// of the source clock (a seek, a loop) by more than jump_s starts the offset afresh.
class CaptureClock {
 public:
  // One frame: its capture timestamp on the source's clock and when the host received it
  // (steady clock, s). Non-finite values are ignored.
  void Observe(double source_time_s, double host_arrival_s);
  // The capture time on the host's steady clock (s); NaN before the first Observe or for NaN input.
  double ToHost(double source_time_s) const;
  bool SourceIsHostClock() const { return same_clock_; }
  bool HasObserved() const { return observed_; }
  void Reset();

  double same_clock_s = 2.0;  // |arrival - timestamp| below this: the source stamps on the host clock
  double jump_s = 1.0;        // the source clock jumped: re-estimate the offset

 private:
  bool observed_ = false;
  bool same_clock_ = false;
  double offset_s_ = 0.0;
};

// The last `capacity` capture -> display latencies (ms).
class LatencyWindow {
 public:
  explicit LatencyWindow(size_t capacity = 120);  // throws facecap::Error for capacity 0
  void Add(double latency_ms);                    // non-finite values are ignored
  void Clear() { values_.clear(); }
  size_t size() const { return values_.size(); }
  size_t capacity() const { return capacity_; }
  bool empty() const { return values_.empty(); }
  double MedianMs() const;  // of the window (mean of the middle two for an even count); NaN when empty
  double WorstMs() const;   // the largest in the window; NaN when empty
  double LatestMs() const;  // NaN when empty

 private:
  size_t capacity_;
  std::deque<double> values_;
};

}  // namespace facecap::perform
