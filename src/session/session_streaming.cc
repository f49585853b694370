// The Session's live link (issue 13): StartStream / StopStream. The frames themselves leave from
// the Perform worker's thread the moment each is solved (PerformConfig::on_solved -> LiveLink::Send),
// so the latency shown (capture -> packet sent) does not include a wait for the UI's poll.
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
  stream::OscUrl url;
  if (why.empty()) {
    try {
      url.host = request.host;
      url.port = request.port;
      url.local_port = request.local_port;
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
  streaming_.link->Open(std::move(streamer));
  streaming_.url = url;
  streaming_.streaming = true;
  streaming_.error.clear();
  streaming_.stats = streaming_.link->stats();
  const std::string what = std::string("streaming ") + stream::StreamFormatName(request.format) + " to osc://" +
                           request.host + ":" + std::to_string(request.port);
  log_.Info(what);
  return {true, what};
}

void Session::StopStream() {
  if (!streaming_.streaming) return;
  const stream::StreamStats st = streaming_.link->Close();
  char line[200];
  std::snprintf(line, sizeof(line),
                "stream stopped: %lld frames sent, %lld send errors, capture -> sent latency median %.2f ms",
                static_cast<long long>(st.frames_sent), static_cast<long long>(st.send_errors), st.latency_median_ms);
  log_.Info(line);
  streaming_.stats = st;
  streaming_.streaming = false;
  ++streaming_.revision;
}

void Session::PollStream() {
  if (!streaming_.streaming) return;
  const stream::StreamStats st = streaming_.link->stats();
  if (st.send_errors > 0 && streaming_.stats.send_errors == 0) log_.Warning(st.last_error);  // once, not per frame
  streaming_.stats = st;
}

}  // namespace facecap::session
