// The Session's live link (issue 13): StartStream / StopStream and the frame the run hands over.
// Frames are sent on the polling thread as the run collects them from the worker, so the latency
// shown (capture -> packet sent) includes the wait for the next poll.
#include <cstdio>

#include "facecap/core/error.h"
#include "facecap/session/session.h"

namespace facecap::session {

Status Session::StartStream(const StreamRequest& request) {
  streaming_.request = request;
  std::string why;
  if (request.host.empty())
    why = "streaming: no host given";
  else if (request.port <= 0 || request.port > 65535)
    why = "streaming: port " + std::to_string(request.port) + " is not a UDP port (1..65535)";
  std::unique_ptr<stream::OscStreamer> streamer;
  if (why.empty()) {
    try {
      stream::OscUrl url;
      url.host = request.host;
      url.port = request.port;
      streamer = std::make_unique<stream::OscStreamer>(url, request.format);
    } catch (const std::exception& e) {
      why = e.what();
    }
  }
  ++streaming_.revision;
  if (!why.empty()) {
    streaming_.error = why;
    log_.Warning(why);
    return {false, why};
  }
  streaming_.streamer = std::move(streamer);
  streaming_.error.clear();
  streaming_.stats = streaming_.streamer->stats();
  const std::string what = std::string("streaming ") + stream::StreamFormatName(request.format) + " to osc://" +
                           request.host + ":" + std::to_string(request.port);
  log_.Info(what);
  return {true, what};
}

void Session::StopStream() {
  if (!streaming_.streamer) return;
  const stream::StreamStats st = streaming_.streamer->stats();
  char line[200];
  std::snprintf(line, sizeof(line), "stream stopped: %lld frames sent, %lld send errors, latency median %.2f ms",
                static_cast<long long>(st.frames_sent), static_cast<long long>(st.send_errors), st.latency_median_ms);
  log_.Info(line);
  streaming_.stats = st;
  streaming_.streamer.reset();
  ++streaming_.revision;
}

void Session::StreamResult(const PerformOutput& out, const perform::HeadSample& head) {
  StreamingPart& s = streaming_;
  if (!s.streamer || !face_.model) return;
  if (!s.arkit || s.arkit_mapping != mapping_.revision || s.arkit_face_revision != face_.revision) {
    try {
      s.arkit = std::make_unique<perform::ArkitMapper>(*face_.model, mapping_.correspondences);
    } catch (const std::exception& e) {
      s.arkit.reset();
      s.error = std::string("streaming: ") + e.what();
      log_.Error(s.error);
      StopStream();
      return;
    }
    s.arkit_face = face_.model;
    s.arkit_mapping = mapping_.revision;
    s.arkit_face_revision = face_.revision;
  }
  perform::ArkitValues channels{};
  try {
    channels = s.arkit->Map(out.frame);
  } catch (const std::exception& e) {  // sizes disagree: a frame from a stale pipeline
    log_.Warning(std::string("streaming: frame skipped: ") + e.what());
    return;
  }
  std::vector<std::string> dof_names;
  for (int d = 0; d < face_.model->DofCount(); ++d) dof_names.push_back(face_.model->DofName(d));
  std::vector<std::string> statuses(out.markers_in_head_mm.size());
  for (size_t i = 0; i < statuses.size(); ++i) statuses[i] = out.markers_in_head_mm[i] ? "tracked" : "lost";
  std::vector<std::string> labels = mapping_.names;
  labels.resize(out.markers_in_head_mm.size());
  const bool ok = s.streamer->Send(
      stream::MakeStreamFrame(out.frame, channels, head, dof_names, labels, out.markers_in_head_mm, statuses));
  const stream::StreamStats st = s.streamer->stats();
  if (!ok && st.send_errors == 1) log_.Warning("streaming: " + st.last_error);  // once, not per frame
  s.stats = st;
}

}  // namespace facecap::session
