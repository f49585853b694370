// The live link's send path (issue 13), thread-safe: the Perform worker's thread streams each frame
// the moment it is solved (PerformConfig::on_solved), so the capture -> sent latency does not wait
// for the UI's poll. Session::StartStream / StopStream open and close it from the polling thread
// while the worker may be sending; every call takes one lock (a send is ~0.05 ms on the loopback).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "facecap/session/perform_worker.h"
#include "facecap/stream/osc_streamer.h"

namespace facecap::session {

// What a run's frames are streamed with: the DOF names (muscles, then the jaw), the marker labels
// (layout order) and, for a character, its own target names (its weights replace the ARKit channels).
struct LiveLinkNames {
  std::vector<std::string> dof_names;
  std::vector<std::string> marker_labels;
  std::vector<std::string> character_targets;  // empty: the 52 ARKit channels
};

// One bundle's latency, capture timestamp -> liblo returned from the send (ms).
struct PacketLatency {
  int64_t frame = 0;
  double latency_ms = 0;
};

class LiveLink {
 public:
  // Streams through `streamer` from now on (replacing one that was open). Any thread.
  void Open(std::unique_ptr<stream::OscStreamer> streamer);
  // Stops streaming; returns the final counts (frames_sent 0 when nothing was open).
  stream::StreamStats Close();
  bool on() const;
  // A run starts: what its frames carry (see LiveLinkNames).
  void Configure(LiveLinkNames names);
  // One solved frame as one bundle, on the caller's thread (the worker's); nothing when closed.
  // Never throws: a send error is counted in stats().
  void Send(const PerformOutput& out);
  // Counts and packets/s; latency median / p95 / max over the last kLatencyCapacity packets.
  stream::StreamStats stats() const;
  // The last `capacity` packets' latencies, oldest first (what the Perform step's median is made of).
  std::vector<PacketLatency> RecentLatencies() const;
  static constexpr size_t kLatencyCapacity = 600;

 private:
  mutable std::mutex mutex_;
  std::unique_ptr<stream::OscStreamer> streamer_;
  stream::StreamStats last_stats_;
  LiveLinkNames names_;
  std::deque<PacketLatency> latencies_;
};

}  // namespace facecap::session
