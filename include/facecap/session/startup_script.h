// A list of session operations played one after another at start-up (the studio's --mesh,
// --markers, --setup, --fit-actor, --perform-frame, --perform-run, --export ...; a test's fixture). Each step
// starts once the previous one has finished; a failed step (its message is in the log) ends the
// script, so a missing file is reported and nothing after it pretends to work.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "facecap/session/session.h"

namespace facecap::session {

struct ScriptStep {
  std::string name;
  // Starts the operation; quick operations return JobQueue::Finished(...).
  std::function<JobHandle(Session&)> start;
  // When given, the step lasts until this holds as well (a run that plays to its end).
  std::function<bool(const Session&)> until;
  bool blocking = true;              // false: the next step starts at once (opening a source)
  bool background = false;           // a picture need not wait for it (a live neutral may never come)
  bool continue_on_failure = false;  // the next step starts even when this one failed (exports)
};

class StartupScript {
 public:
  void Add(ScriptStep step) { steps_.push_back(std::move(step)); }
  // Once per frame after Session::Poll: finishes the current step and starts the next ones.
  void Poll(Session& session);
  bool Done() const;     // every step finished, or one failed and ended the script
  bool Settled() const;  // Done, or only background steps remain
  bool Failed() const { return failed_; }
  size_t size() const { return steps_.size(); }
  // The steps' names with their outcome so far ("Load take: ok"), for logs and tests.
  std::vector<std::string> Report() const;

 private:
  struct Started {
    size_t step;
    JobHandle handle;
  };
  std::vector<ScriptStep> steps_;
  size_t next_ = 0;                 // the next step to start
  std::optional<Started> current_;  // the blocking step in progress
  std::vector<Started> detached_;   // non-blocking steps started
  std::vector<std::string> report_;
  bool failed_ = false;
};

// What the studio's start-up options ask for, as a script.
struct StartupOptions {
  std::string mesh_path;  // empty: the default face
  MeshLoadOptions mesh_options;
  std::string expression;                   // shown once the face has its rig (joy, anger, ...)
  std::optional<SourceRequest> source;      // opened at start (--source)
  std::string markers;                      // a marker take, "synth", or "live" (the Track step's neutral)
  std::string setup_path;                   // a setup file (else --markers auto-suggests, accepts, fits)
  bool fit_actor = false;                   // fit the rig to the take once mapped (FitActorRig, holds found)
  int perform_frame = -1;                   // >= 0: process the take and show this recorded frame
  bool perform_run = false;                 // stream the take through the worker to its end
  std::optional<StreamRequest> stream;      // open the OSC stream before the run (--stream)
  std::optional<ExportOptions> export_all;  // export every kind once performed
};

StartupScript MakeStartupScript(const StartupOptions& options);

}  // namespace facecap::session
