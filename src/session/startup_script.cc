#include "facecap/session/startup_script.h"

namespace facecap::session {
namespace {

// A quick operation's outcome as a handle (its failure is already in the log).
JobHandle Outcome(Session& session, const std::string& name, const Status& status) {
  return session.jobs().Finished(name, status.ok ? std::string() : status.message, true);
}

ScriptStep Step(std::string name, std::function<JobHandle(Session&)> start,
                std::function<bool(const Session&)> until = {}) {
  ScriptStep step;
  step.name = std::move(name);
  step.start = std::move(start);
  step.until = std::move(until);
  return step;
}

}  // namespace

void StartupScript::Poll(Session& session) {
  while (!failed_) {
    if (current_) {
      const ScriptStep& step = steps_[current_->step];
      if (current_->handle.running()) return;
      if (!current_->handle.ok()) {
        report_.push_back(step.name + ": " + JobStateName(current_->handle.state()));
        const bool go_on = step.continue_on_failure;
        current_.reset();
        if (!go_on) {
          failed_ = true;
          session.log().Warning("start-up: '" + step.name + "' did not succeed; the rest of the start-up is skipped");
          return;
        }
        continue;
      }
      if (step.until && !step.until(session)) return;
      report_.push_back(step.name + ": ok");
      current_.reset();
    }
    if (next_ >= steps_.size()) return;
    const size_t index = next_++;
    const ScriptStep& step = steps_[index];
    JobHandle handle = step.start(session);
    if (step.blocking)
      current_ = Started{index, handle};
    else
      detached_.push_back({index, handle});
  }
}

bool StartupScript::Done() const {
  for (const Started& s : detached_)
    if (s.handle.running()) return false;
  return failed_ || (!current_ && next_ >= steps_.size());
}

bool StartupScript::Settled() const {
  if (Done()) return true;
  for (const Started& s : detached_)
    if (s.handle.running()) return false;
  if (!current_ || !steps_[current_->step].background) return false;
  for (size_t i = next_; i < steps_.size(); ++i)
    if (!steps_[i].background) return false;
  return true;
}

std::vector<std::string> StartupScript::Report() const { return report_; }

StartupScript MakeStartupScript(const StartupOptions& o) {
  StartupScript script;
  if (o.source) {
    const SourceRequest request = *o.source;
    ScriptStep open = Step("Open source", [request](Session& s) { return s.OpenSource(request); });
    open.blocking = false;
    script.Add(open);
  }
  const std::string mesh = o.mesh_path.empty() ? DefaultFacePath() : o.mesh_path;
  const MeshLoadOptions mesh_options = o.mesh_options;
  script.Add(Step("Load mesh", [mesh, mesh_options](Session& s) {
    return IsCharacterPath(mesh) ? s.LoadCharacter(mesh) : s.LoadMesh(mesh, mesh_options);
  }));
  if (!o.expression.empty()) {
    const std::string expression = o.expression;
    script.Add(Step("Show expression " + expression, [expression](Session& s) {
      const bool ok = s.ShowExpression(expression, 0.8);
      return s.jobs().Finished("Show expression", ok ? "" : "no expression '" + expression + "' on this face");
    }));
  }
  const bool auto_map = !o.markers.empty() && o.setup_path.empty();
  if (auto_map) {
    // A mesh without a rig gets the default one carried onto it (the synthetic take needs a rig).
    script.Add(Step("Carry the default rig", [](Session& s) {
      return s.face().model ? s.jobs().Finished("Carry the default rig") : s.TransferRig();
    }));
  }
  if (o.markers == "live") {
    ScriptStep live = Step(
        "Wait for the Track step's neutral", [](Session& s) { return s.jobs().Finished("live"); },
        [](const Session& s) { return s.markers().HasNeutral() && !s.mapping().names.empty(); });
    live.background = true;
    script.Add(live);
  } else if (!o.markers.empty()) {
    const std::string markers = o.markers;
    script.Add(Step("Load take", [markers](Session& s) { return s.LoadTake(markers); }));
  }
  const bool background = o.markers == "live";
  auto add = [&](ScriptStep step) {
    step.background = background;
    script.Add(std::move(step));
  };
  if (!o.setup_path.empty()) {
    const std::string setup = o.setup_path;
    add(Step("Load setup", [setup](Session& s) { return s.LoadSetup(setup); }));
  } else if (auto_map) {
    add(Step("Suggest", [](Session& s) { return s.Suggest(); }));
    add(Step("Accept all", [](Session& s) {
      s.AcceptAllPairs();
      return s.jobs().Finished("Accept all");
    }));
    add(Step("Fit RBF", [](Session& s) {
      const perform::RbfFitSummary summary = s.FitRbf();
      return Outcome(s, "Fit RBF", {s.mapping().rbf.has_value(), summary.message});
    }));
  }
  if (o.fit_actor)  // the take as a range-of-motion take, its holds found (Perform's Actor fit)
    add(Step("Fit the rig to the actor", [](Session& s) { return s.FitActorRig({}); }));
  const int frame = o.perform_frame >= 0 ? o.perform_frame : (o.export_all ? 0 : -1);
  if (frame >= 0) {
    add(Step("Process take", [](Session& s) { return s.ProcessTake(); }));
    add(Step("Show frame " + std::to_string(frame), [frame](Session& s) {
      s.ShowRecordedFrame(frame);
      return s.jobs().Finished("Show frame");
    }));
  }
  if (o.stream) {
    const StreamRequest request = *o.stream;
    add(Step("Stream", [request](Session& s) { return Outcome(s, "Stream", s.StartStream(request)); }));
  }
  if (o.perform_run) {
    add(Step(
        "Run", [](Session& s) { return Outcome(s, "Run", s.StartRun({})); },
        // A take plays to its end (and the report follows); a live run never ends.
        [](const Session& s) { return s.mapping().source == MarkerSource::kLive || !s.run().Active(); }));
  }
  if (o.export_all) {
    const ExportOptions options = *o.export_all;
    for (ExportKind kind : kExportKinds) {
      ScriptStep step = Step(std::string("Export ") + ExportKindName(kind),
                             [kind, options](Session& s) { return s.Export(kind, options); });
      step.continue_on_failure = true;
      add(step);
    }
  }
  return script;
}

}  // namespace facecap::session
