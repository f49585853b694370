// The live link from Perform (issue 13): one OSC streamer (stream/osc_streamer.h) inside a
// thread-safe LiveLink that the run's worker hands every frame to the moment it is solved, with
// the ARKit channels (perform/arkit_channels.h) and the head pose (perform/head_motion.h) the worker
// computed for it. Session::StartStream / StopStream change it.
#pragma once

#include <memory>
#include <string>

#include "facecap/session/live_link.h"
#include "facecap/stream/osc_streamer.h"

namespace facecap::session {

// Where and how to stream.
struct StreamRequest {
  std::string host = "127.0.0.1";
  int port = 39539;  // VMC's usual receiver port (VSeeFace, Warudo)
  stream::StreamFormat format = stream::StreamFormat::kVmc;
  int local_port = 0;  // the UDP port sent from (osc://HOST:PORT?from=N); 0 = any
};

struct StreamingPart {
  std::shared_ptr<LiveLink> link = std::make_shared<LiveLink>();  // the worker sends through it
  stream::OscUrl url;                                             // where it streams now (when on)
  StreamRequest request;                                          // the last one asked for
  std::string error;          // why the last StartStream failed; empty when it did not
  stream::StreamStats stats;  // refreshed by every poll while on (latency over the last packets)
  bool streaming = false;
  int revision = 0;
  bool on() const { return streaming; }
};

}  // namespace facecap::session
