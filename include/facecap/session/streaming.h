// The live link from Perform (issue 13): one OSC streamer (stream/osc_streamer.h) that the run
// hands every performed frame to, with the ARKit channels (perform/arkit_channels.h) and the head
// pose (perform/head_motion.h) computed for it. Session::StartStream / StopStream change it.
#pragma once

#include <memory>
#include <string>

#include "facecap/perform/arkit_channels.h"
#include "facecap/perform/head_motion.h"
#include "facecap/stream/osc_streamer.h"

namespace facecap::session {

// Where and how to stream.
struct StreamRequest {
  std::string host = "127.0.0.1";
  int port = 39539;  // VMC's usual receiver port (VSeeFace, Warudo)
  stream::StreamFormat format = stream::StreamFormat::kVmc;
};

struct StreamingPart {
  std::unique_ptr<stream::OscStreamer> streamer;  // null: not streaming
  StreamRequest request;                          // the last one asked for
  std::string error;                              // why the last StartStream failed; empty when it did not
  stream::StreamStats stats;                      // refreshed after each poll that sent
  // Built for the face and mapping the run uses (rebuilt when their revisions change).
  std::unique_ptr<perform::ArkitMapper> arkit;
  std::shared_ptr<const face::FaceModel> arkit_face;  // keeps the model the mapper refers to alive
  int arkit_mapping = -1, arkit_face_revision = -1;
  int revision = 0;
  bool on() const { return streamer != nullptr; }
};

}  // namespace facecap::session
