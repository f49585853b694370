// The live performance run's state (Session::StartRun): the worker (map -> IK -> deform off the
// caller's thread), where it is in the take, the newest result, and the rates and latencies shown.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <utility>

#include "facecap/perform/frame_latency.h"
#include "facecap/session/perform_worker.h"
#include "facecap/session/performance_recording.h"

namespace facecap::session {

struct RunOptions {
  bool record = true;  // append each performed frame to a new recording
  bool loop = false;   // a take starts again at its end (else the run stops there)
  double speed = 1.0;  // take time per wall time
};

struct PerformRun {
  std::unique_ptr<PerformWorker> worker;
  int worker_mapping = -1, worker_ik = -1, worker_face = -1;  // the revisions it was built from
  int worker_character = -1;
  bool running = false;
  int draining_polls = 0;  // after Stop: polls that still collect the worker's last results
  RunOptions options;
  double take_clock_s = 0;       // position in the take
  int take_frame = -1;           // the take frame last sent
  int64_t last_live_frame = -1;  // the tracker frame last sent
  PerformClock::time_point last_tick;
  std::deque<PerformClock::time_point> shown_times;  // the last second of shown results
  perform::LatencyWindow latency{120};               // capture -> shown, the last 120 frames
  int64_t dropped_at_start = 0;
  bool first_result_logged = false;
  std::optional<PerformOutput> current;             // the newest result shown
  std::shared_ptr<PerformanceRecording> recording;  // being recorded (null: not recording)
  bool Active() const { return running || draining_polls > 0; }
  int64_t Dropped() const { return worker ? worker->dropped() - dropped_at_start : 0; }
  double FacesPerSecond() const { return running ? static_cast<double>(shown_times.size()) : 0.0; }
};

}  // namespace facecap::session
