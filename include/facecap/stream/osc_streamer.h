// Live link: a performance streamed over OSC (UDP) through liblo (Debian liblo-dev), one bundle per
// frame, in one of two address spaces (docs/perform.md, "Streaming"):
//  - VMC, as VSeeFace, Warudo and VNyan receive it (Virtual Motion Capture protocol, "perfect
//    sync"): /VMC/Ext/OK i(loaded) i(calibration state) i(calibration mode) i(tracking),
//    /VMC/Ext/T f(time), /VMC/Ext/Bone/Pos s("Head") f(px py pz) f(qx qy qz qw) in Unity's
//    left-handed frame (metres), /VMC/Ext/Blend/Val s(name) f(value) per channel, then
//    /VMC/Ext/Blend/Apply;
//  - facecap's own: /facecap/frame i(frame) d(time_s) d(capture_time_s), /facecap/muscle/<name>
//    f, /facecap/jaw f(rad), /facecap/head f(qx qy qz qw) f(tx ty tz mm) i(tracked),
//    /facecap/blend/<name> f, /facecap/marker/<label> f(x y z mm, head frame) s(status).
// The studio's Perform step can own one OscStreamer and call Send each frame; stats() gives the
// packets per second and the capture -> sent latency to show.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facecap/perform/arkit_channels.h"
#include "facecap/perform/frame_latency.h"
#include "facecap/perform/head_motion.h"
#include "facecap/perform/performance_pipeline.h"

namespace facecap::stream {

// Where to stream: osc://HOST:PORT (also osc.udp://), optionally ?from=LOCAL_PORT to send from a
// fixed local UDP port (some receivers filter by sender port).
struct OscUrl {
  std::string host;
  int port = 0;
  int local_port = 0;  // 0 = any
  std::string ToString() const;
};
// Throws facecap::Error saying what is wrong with the URL ("--stream 'osc://x': no port ...").
OscUrl ParseOscUrl(const std::string& url);

enum class StreamFormat { kVmc, kFacecap };
std::optional<StreamFormat> ParseStreamFormat(const std::string& name);  // "vmc", "facecap"
const char* StreamFormatName(StreamFormat format);

struct StreamMarker {
  std::string label;
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // head frame, mm (NaN = not seen)
  std::string status;                                     // tracked | carried | lost
};

// One frame to stream.
struct StreamFrame {
  int64_t index = 0;
  double time_s = 0;                                                 // on the take's clock
  double capture_time_s = std::numeric_limits<double>::quiet_NaN();  // host steady clock; NaN = now
  std::vector<std::string> blend_names;                              // the ARKit channels, or a character's own targets
  std::vector<double> blend_values;
  std::vector<std::string> muscle_names;
  std::vector<double> muscle_values;
  double jaw_rad = 0;
  perform::HeadSample head;
  std::vector<StreamMarker> markers;
};

// A StreamFrame from one solved frame: the ARKit channels as the blend channels (or `blend_names`
// / `blend_values` when given, e.g. a character's own weights), the muscles and jaw (dof_names: the
// IK model's, jaw last), the head, and the markers (labels, head-frame positions, statuses; the
// positions may be nullopt).
StreamFrame MakeStreamFrame(const perform::PerformedFrame& frame, const perform::ArkitValues& arkit,
                            const perform::HeadSample& head, const std::vector<std::string>& dof_names,
                            const std::vector<std::string>& labels,
                            const std::vector<std::optional<Eigen::Vector3d>>& markers_in_head_mm,
                            const std::vector<std::string>& statuses);

struct StreamStats {
  int64_t frames_sent = 0;  // bundles that left
  int64_t send_errors = 0;  // bundles that failed
  size_t bytes_sent = 0;
  double packets_per_s = 0;                                             // over the last second of sends
  double latency_median_ms = std::numeric_limits<double>::quiet_NaN();  // capture -> sent, whole run
  double latency_p95_ms = std::numeric_limits<double>::quiet_NaN();
  double latency_max_ms = std::numeric_limits<double>::quiet_NaN();
  double latency_latest_ms = std::numeric_limits<double>::quiet_NaN();
  std::string last_error;  // empty when every send succeeded
};

class OscStreamer {
 public:
  // Resolves the host and, for a local port, binds it. Throws facecap::Error for a host that does
  // not resolve or a local port in use.
  OscStreamer(const OscUrl& url, StreamFormat format);
  ~OscStreamer();
  OscStreamer(const OscStreamer&) = delete;
  OscStreamer& operator=(const OscStreamer&) = delete;

  // Sends one bundle. Returns false on a send error (e.g. an unreachable network); the error is
  // counted and kept in stats().last_error, and later frames are still tried.
  bool Send(const StreamFrame& frame);
  StreamStats stats() const;
  // The counts, the last latency and packets/s without the run's percentiles (no sort: cheap
  // enough to call after every send).
  StreamStats counts() const;
  const OscUrl& url() const { return url_; }
  StreamFormat format() const { return format_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  OscUrl url_;
  StreamFormat format_;
  StreamStats stats_;
  std::vector<double> latencies_ms_;
  std::deque<double> recent_send_s_;
};

// Replays a take at its own rate: WaitUntil(t) sleeps until the take's time t is due on the
// host's steady clock (the first call defines the start) and returns that due time, the frame's
// stand-in capture time. When the caller falls behind by more than `max_behind_s` (a frame took
// too long), the schedule slips to now instead of queueing later frames behind it, as a camera
// would not deliver frames faster to catch up; slips() counts those.
class ReplayClock {
 public:
  explicit ReplayClock(double max_behind_s = 0.010) : max_behind_s_(max_behind_s) {}
  double WaitUntil(double take_time_s);
  int slips() const { return slips_; }

 private:
  double max_behind_s_;
  bool started_ = false;
  double start_host_s_ = 0, start_take_s_ = 0;
  int slips_ = 0;
};

}  // namespace facecap::stream
