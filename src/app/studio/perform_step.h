// The Perform step (paper sec. 6, issue 7 "Live"): markers -> RBF map -> muscle IK -> deformed
// face, run by the session (Session::StartRun, ProcessTake), fed by the Track step live or by the
// Map step's marker take played as a virtual camera at its own rate. Shows fps, dropped frames and
// latency; plays back and scrubs the recording on a timeline; plots contraction curves; shows the
// estimated expression and the per-marker IK residual. Fits the rig to the actor from the Map
// step's range-of-motion take (Session::FitActorRig, issue 12).
#pragma once

#include <string>
#include <vector>

#include "facecap/session/jobs.h"
#include "facecap/session/perform_worker.h"
#include "facecap/stream/osc_streamer.h"

namespace facecap::app {

struct Studio;

// The Perform view's own state; the run, the recording and the frame shown are the session's.
struct PerformStepState {
  bool record = true;  // a run records each performed frame
  bool loop = false;   // the take (running) or the recording (playing) starts again at its end
  float speed = 1.f;
  session::JobHandle process_job;
  // Playing the recording back.
  bool playing = false;
  double play_clock_s = 0;
  session::PerformClock::time_point last_tick;
  // Curves.
  std::vector<bool> plot_dof;
  bool plot_chosen = false;  // the user picked the plotted DOFs (else the four that move most)
  // Streaming (the session owns the stream; these are what is typed).
  char stream_host[128] = "127.0.0.1";
  int stream_port = 39539;
  stream::StreamFormat stream_format = stream::StreamFormat::kVmc;
  // The actor fit (Session::FitActorRig; its job and result are the session's face()).
  char fit_holds[160] = "";   // "" = found in the take
  char fit_neutral[32] = "";  // "" = the mapping's neutral
  int fit_iterations = 4;
  float fit_max_shift_mm = 6.f;
  std::string fit_error;              // the ranges typed could not be read
  session::JobHandle fit_opened_for;  // the fit whose section was opened for it
};

void DrawPerformStep(Studio& studio);
void TickPerformStep(Studio& studio);

}  // namespace facecap::app
