// The Perform step (paper sec. 6, issue 7 "Live"): markers -> RBF map -> muscle IK -> deformed
// face on a worker thread (PerformWorker), fed by the Track step live or by the Map step's marker
// take played as a virtual camera at its own rate. Shows fps, dropped frames and latency; records
// the performance, plays it back and scrubs it on a timeline; plots contraction curves; shows the
// estimated expression and the per-marker IK residual.
#pragma once

#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "app/studio/perform_recording.h"
#include "app/studio/perform_worker.h"
#include "facecap/perform/frame_latency.h"

namespace facecap::app {

struct Studio;

struct PerformStepState {
  // Options (archived in the setup file).
  int solver = 0;          // 0 = damped least squares (default), 1 = Jacobian transpose (paper's Algorithm 2)
  bool physical = false;   // the solved contractions drive the Face step's tissue simulation
  // The live pipeline.
  std::unique_ptr<PerformWorker> worker;
  int worker_revision = -1, worker_solver = -1;
  bool worker_physical = false;
  const void* worker_face = nullptr;
  bool running = false;            // streaming the source through the worker
  int draining_frames = 0;         // after Stop: UI frames to keep recording the worker's last results
  bool record = true;              // append each performed frame to the recording
  bool loop = false;
  double take_clock_s = 0;         // position in the take while streaming it
  int take_frame = -1;             // the take frame last sent
  int64_t last_live_frame = -1;    // the Track step frame last sent
  PerformClock::time_point last_tick;
  // Statistics.
  std::deque<PerformClock::time_point> shown_times;  // the last second of shown results
  perform::LatencyWindow latency{120};               // capture -> display, the last 120 shown frames
  double fps = 0;
  int64_t dropped_at_start = 0;
  std::optional<PerformOutput> current;              // the newest result shown
  // The recording.
  std::shared_ptr<PerformanceRecording> recording;
  int timeline_frame = 0;
  bool playing = false;
  double play_clock_s = 0;
  float speed = 1.f;
  int shown_recorded = -1;          // the recorded frame on the face
  bool processing = false;          // "Process the whole take" running
  // Curves.
  std::vector<bool> plot_dof;
  // Start-up automation (studio --perform-frame N): process the take, then show frame N.
  int start_frame = -1;
  bool auto_run = false;            // studio --perform-run: press Run once the Map step is ready
  bool auto_running = false;        // the auto run is on until the take ends (screenshot waits for it)
  bool first_result_logged = false;
  bool plot_chosen = false;         // the user picked the plotted DOFs (else the four that move most)
};

void DrawPerformStep(Studio& studio);
void TickPerformStep(Studio& studio);
bool PerformBusy(const Studio& studio);  // start-up automation still working (screenshot mode)

}  // namespace facecap::app
