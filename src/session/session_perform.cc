// The Session's performing operations (paper sec. 6): processing the take into a recording, the
// live run through the worker, the recorded frame on the face, and the exports.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "facecap/core/error.h"
#include "facecap/perform/face_ik_model.h"
#include "facecap/perform/head_motion.h"
#include "facecap/session/session.h"
#include "facecap/stream/osc_streamer.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;

// The frame as the recording keeps it. When the pipeline estimated no expression and `model` is
// given (the polling thread only), it is estimated from the face model.
RecordedFrame ToRecorded(const PerformOutput& out, const face::FaceModel* model = nullptr,
                         const std::vector<face::Expression>* expressions = nullptr) {
  RecordedFrame r;
  r.index = out.frame.index;
  r.time_s = out.frame.time_s;
  r.dofs = perform::ToStdVector(out.frame.dofs);
  r.markers_in_head_mm = out.markers_in_head_mm;
  r.targets_mm = out.frame.targets_mm;
  r.residual_mm = out.frame.residual_mm;
  r.ik_rms_mm = out.frame.ik.rms_residual_mm;
  r.ik_iterations = out.frame.ik.iterations;
  r.markers_used = out.frame.markers_used;
  r.timings = out.frame.timings;
  r.corrective_residual_mm = out.frame.corrective_residual_mm;
  r.corrective_used = out.frame.corrective_used;
  r.muscle_weight = out.frame.muscle_weight;
  r.corrective_motion_mm = out.frame.corrective_motion_mm;
  r.arkit = out.arkit;
  r.head_yaw_pitch_roll_rad = out.head.yaw_pitch_roll_rad;
  r.character_weights = out.character_weights;
  r.head_tracked = out.head.tracked;
  r.head_rotation = out.head.rotation;
  r.head_translation_mm = out.head.translation_mm;
  if (out.frame.expression)
    r.expression = *out.frame.expression;
  else if (model && expressions && !expressions->empty())
    r.expression = face::EstimateExpression(model->rig(), *expressions, r.dofs);
  return r;
}

constexpr int kDrainPolls = 30;  // polls after Stop that still collect the worker's results

}  // namespace

void Session::SetIkSolver(perform::IkSolverKind solver) {
  if (ik_.solver == solver) return;
  ik_.solver = solver;
  ++ik_.revision;
}

void Session::SetDeformMode(perform::DeformMode mode) {
  if (ik_.mode == mode) return;
  ik_.mode = mode;
  ++ik_.revision;
  ++pose_.revision;  // the face is shown another way
}

void Session::SetIkOptions(const perform::IkOptions& options) {
  ik_.options = options;
  ik_.solver = options.solver;
  ++ik_.revision;
}

void Session::SetCorrective(const perform::CorrectiveOptions& options) {
  ik_.corrective = options;
  ++ik_.revision;
}

perform::PipelineOptions Session::PipelineOptions() const {
  perform::PipelineOptions o;
  o.ik = ik_.options;
  o.ik.solver = ik_.solver;
  o.corrective = ik_.corrective;
  // Physical mode: the worker solves the IK only; the view's tissue integrates the skin.
  o.deform_full_mesh = ik_.mode != perform::DeformMode::kPhysical;
  o.expressions = face_.expressions;
  if (character_.character) {  // the character's blended shapes are the output mesh, not the muscles'
    o.deform_full_mesh = false;
    o.corrective.kind = perform::CorrectiveKind::kNone;
  }
  return o;
}

std::shared_ptr<PerformanceRecording> Session::NewRecording() const {
  auto r = std::make_shared<PerformanceRecording>();
  for (int d = 0; d < face_.model->DofCount(); ++d) r->dof_names.push_back(face_.model->DofName(d));
  r->marker_names = mapping_.names;
  const bool live = mapping_.source == MarkerSource::kLive;
  r->source = live ? "live" : (mapping_.take ? mapping_.take->source : "take");
  r->rate_hz = !live && mapping_.take ? mapping_.take->rate_hz : 30.0;
  r->character = character_.character;
  return r;
}

JobHandle Session::ProcessTake(const ProcessOptions& process) {
  const std::string name = "Perform the take";
  if (!face_.model) return jobs_.Finished(name, "the face has no muscle rig yet (Face or Map step)");
  if (!mapping_.take) return jobs_.Finished(name, "no marker take is loaded (Map step)");
  if (!mapping_.Ready()) return jobs_.Finished(name, "map the markers first: pairs and a fitted RBF (Map step)");
  auto take = mapping_.take;
  auto recording = NewRecording();
  std::shared_ptr<const face::FaceModel> model = face_.model;
  const auto corr = mapping_.correspondences;
  const auto rbf = *mapping_.rbf;
  const auto neutral = mapping_.neutral_in_head_mm;
  perform::PipelineOptions options = PipelineOptions();
  options.physical = process.simulate_tissue && ik_.mode == perform::DeformMode::kPhysical && !character_.character;
  if (!process.corrective) options.corrective.kind = perform::CorrectiveKind::kNone;
  // The recording keeps contractions (the face is deformed again when shown or exported); the
  // mesh is made here only for what needs it: the tissue, and the corrective layer's residuals.
  options.deform_full_mesh = options.physical || options.corrective.kind != perform::CorrectiveKind::kNone;
  auto character = character_.character;
  std::shared_ptr<LiveLink> link = streaming_.link;
  if (link->on()) {
    LiveLinkNames names;
    names.dof_names = recording->dof_names;
    names.marker_labels = mapping_.names;
    if (character) names.character_targets = character->target_names;
    link->Configure(std::move(names));
  }
  return jobs_.Submit(
      name,
      [=](JobContext& context) {
        perform::PerformancePipeline pipeline(*model, corr, rbf, neutral, options);
        recording->corrective = pipeline.shared_corrective_layer();
        // Physical mode: each frame's simulated skin goes to disk, not memory (long takes).
        std::shared_ptr<FrameSpool> skins;
        if (options.physical) {
          skins = std::make_shared<FrameSpool>(3 * model->rest().positions_mm.size());
          recording->skins = skins;
        }
        std::unique_ptr<perform::BlendshapeSolver> shapes;
        std::unique_ptr<perform::ArkitMapper> arkit;
        try {
          arkit = std::make_unique<perform::ArkitMapper>(*model, corr);
        } catch (const std::exception&) {
          // the frames are still solved, without the ARKit channels
        }
        if (character) shapes = std::make_unique<perform::BlendshapeSolver>(*character, CharacterMarkerVertices(corr));
        // The head's motion from the markers seen in both the camera and the head frame (a tracker
        // CSV has both; a synthetic take has neither and the head holds identity).
        perform::HeadMotion head(perform::MeshFromHead(neutral, corr, model->rest().positions_mm));
        const bool measure_head = take->in_left_mm.size() == take->in_head_mm.size();
        stream::ReplayClock replay;
        for (int f = 0; f < take->frame_count() && !context.cancelled; ++f) {
          const double capture_s = process.realtime ? replay.WaitUntil(take->times_s[f]) : perform::SteadyClockNowS();
          PerformOutput out;
          out.frame = pipeline.Process(take->in_head_mm[f], take->frame_numbers[f], take->times_s[f], capture_s);
          out.markers_in_head_mm = take->in_head_mm[f];
          if (measure_head)
            out.head = head.Add(perform::CameraFromHeadFromMarkers(take->seen_in_head_mm[f], take->in_left_mm[f]));
          if (arkit) out.arkit = arkit->Map(out.frame);
          double character_rms_mm = std::nan("");
          if (shapes) {
            const perform::BlendshapeSolveSummary solved =
                shapes->Solve(out.frame.targets_mm, out.arkit ? &*out.arkit : nullptr);
            out.character_weights = solved.weights;
            if (solved.markers_used > 0) character_rms_mm = solved.rms_residual_mm;
          }
          int64_t skin_frame = -1;
          if (skins)
            skin_frame = skins->Append(out.frame.positions_mm.data()->data(), 3 * out.frame.positions_mm.size());
          out.frame.positions_mm.clear();  // made again from the DOFs when shown or exported
          if (link->on()) {                // the stream carries every marker seen, with its status
            PerformOutput sent = out;
            if (measure_head) {
              sent.markers_in_head_mm = take->seen_in_head_mm[f];
              sent.marker_status = take->status[f];
            }
            link->Send(sent);
          }
          RecordedFrame r = ToRecorded(out);
          r.character_rms_mm = character_rms_mm;
          r.skin_frame = skin_frame;
          recording->frames.push_back(std::move(r));
          context.progress = static_cast<float>(f + 1) / take->frame_count();
        }
        recording->replay_slips = replay.slips();
      },
      [this, recording] {
        recording_.recording = recording;
        recording_.shown_frame = -1;
        ++recording_.revision;
        double rms = 0;
        int n = 0;
        for (const auto& f : recording->frames)
          if (std::isfinite(f.ik_rms_mm)) rms += f.ik_rms_mm * f.ik_rms_mm, ++n;
        char line[160];
        std::snprintf(line, sizeof(line), "performed %d frames: IK residual %.3f mm RMS", recording->frame_count(),
                      n ? std::sqrt(rms / n) : 0.0);
        log_.Info(line);
        ShowRecordedFrame(0);
      });
}

void Session::ShowRecordedFrame(int k) {
  const auto& rec = recording_.recording;
  if (!rec || rec->frames.empty() || !face_.model) return;
  k = std::clamp(k, 0, rec->frame_count() - 1);
  if (recording_.shown_frame == k) return;
  recording_.shown_frame = k;
  ++recording_.revision;
  const RecordedFrame& r = rec->frames[k];
  if (character_.character && r.character_weights.size() == character_.character->target_names.size())
    SetPose(r.dofs, character_.character->PositionsFor(r.character_weights));  // the character's own shapes
  else
    SetPose(r.dofs);
}

Status Session::StartRun(const RunOptions& options) {
  PerformRun& p = run_;
  std::string why;
  if (!face_.model)
    why = "the face has no muscle rig yet (Face or Map step)";
  else if (!mapping_.Ready())
    why = "map the markers first: pairs and a fitted RBF (Map step)";
  else if (mapping_.source == MarkerSource::kTake && !mapping_.take)
    why = "no marker take is loaded (Map step)";
  if (!why.empty()) {
    log_.Warning("cannot perform: " + why);
    return {false, why};
  }
  live_feed_->Attach(nullptr, 0);
  if (!p.worker || p.worker_mapping != mapping_.revision || p.worker_ik != ik_.revision ||
      p.worker_face != face_.revision || p.worker_character != character_.revision) {
    p.worker.reset();
    try {
      PerformConfig config;
      config.face = face_.model;
      config.correspondences = mapping_.correspondences;
      config.rbf = *mapping_.rbf;
      config.neutral_in_head_mm = mapping_.neutral_in_head_mm;
      config.options = PipelineOptions();
      config.character = character_.character;
      config.on_solved = [link = streaming_.link](const PerformOutput& out) { link->Send(out); };
      p.worker = std::make_unique<PerformWorker>(std::move(config));
    } catch (const std::exception& e) {
      log_.Error(std::string("performance pipeline: ") + e.what());
      return {false, e.what()};
    }
    p.worker_mapping = mapping_.revision;
    p.worker_ik = ik_.revision;
    p.worker_face = face_.revision;
    p.worker_character = character_.revision;
  }
  LiveLinkNames names;
  for (int d = 0; d < face_.model->DofCount(); ++d) names.dof_names.push_back(face_.model->DofName(d));
  names.marker_labels = mapping_.names;
  if (character_.character) names.character_targets = character_.character->target_names;
  streaming_.link->Configure(std::move(names));
  p.worker->RestartHead();
  p.options = options;
  p.running = true;
  p.draining_polls = 0;
  p.take_clock_s = 0;
  p.take_frame = -1;
  p.last_live_frame = -1;
  p.dropped_at_start = p.worker->dropped();
  p.latency.Clear();
  p.shown_times.clear();
  p.first_result_logged = false;
  p.current.reset();
  // Live: the tracker's thread may hand frames straight to the worker (live_feed.h).
  if (mapping_.source == MarkerSource::kLive) live_feed_->Attach(p.worker.get(), mapping_.names.size());
  p.last_tick = PerformClock::now();
  p.recording.reset();
  if (options.record) {
    p.recording = NewRecording();
    recording_.recording = p.recording;
    recording_.shown_frame = -1;
    ++recording_.revision;
  }
  return {true, "performing"};
}

void Session::StopRun() {
  if (!run_.running) return;
  live_feed_->Attach(nullptr, 0);
  run_.running = false;
  run_.draining_polls = kDrainPolls;
}

void Session::PollRun() {
  PerformRun& p = run_;
  if (!p.worker) return;
  // A change to what the worker was built from stops the run (the user edits the mapping).
  if (p.running && (p.worker_mapping != mapping_.revision || p.worker_ik != ik_.revision ||
                    p.worker_face != face_.revision || !face_.model)) {
    log_.Warning("performance stopped: the mapping, the IK settings or the face changed");
    StopRun();
  }
  const auto now = PerformClock::now();
  const double dt_s = std::chrono::duration<double>(now - p.last_tick).count();
  p.last_tick = now;
  if (p.running) {
    if (mapping_.source == MarkerSource::kLive) {
      const TrackedMarkers& tm = markers_;
      // A frame the tracker's thread already handed to the worker (live_feed.h) is not sent again.
      if (tm.frame_index != p.last_live_frame && tm.frame_index > live_feed_->last_forwarded() && tm.frame_index >= 0 &&
          tm.in_head_mm.size() == mapping_.names.size()) {
        p.last_live_frame = tm.frame_index;
        p.worker->Submit(LiveInput(tm));
      }
    } else if (const auto& take = mapping_.take; take && take->frame_count() > 0) {
      p.take_clock_s += dt_s * p.options.speed;
      const double t = take->times_s.front() + p.take_clock_s;
      int f =
          static_cast<int>(std::upper_bound(take->times_s.begin(), take->times_s.end(), t) - take->times_s.begin()) - 1;
      f = std::max(f, 0);
      if (f >= take->frame_count() - 1 && p.take_frame >= take->frame_count() - 1) {
        if (p.options.loop) {
          p.take_clock_s = 0;
          p.take_frame = -1;
        } else {
          StopRun();
        }
      } else if (f != p.take_frame) {
        // Every frame since the last poll, in order (the worker drops what it cannot keep up with).
        const bool reset = p.take_frame < 0 || f < p.take_frame;
        const int first = p.take_frame < 0 ? 0 : (f < p.take_frame ? f : p.take_frame + 1);
        for (int k = first; k <= f; ++k)  // a marker take's frame is "captured" when it is emitted
          p.worker->Submit({take->frame_numbers[k], take->times_s[k], take->in_head_mm[k], perform::SteadyClockNowS(),
                            reset && k == first, std::nullopt});
        p.take_frame = f;
      }
    }
  }
  const std::string error = p.worker->TakeError();
  if (!error.empty()) log_.Error("performing: " + error);
  std::vector<PerformOutput> results = p.worker->TakeResults();
  // Each frame already left as one bundle from the worker's thread (PerformConfig::on_solved).
  for (const PerformOutput& out : results)
    if (p.recording && p.Active())
      p.recording->frames.push_back(ToRecorded(out, face_.model.get(), &face_.expressions));
  if (p.recording && p.Active() && !results.empty()) ++recording_.revision;
  if (p.draining_polls > 0 && --p.draining_polls == 0 && p.recording) {
    char line[220];
    std::snprintf(line, sizeof(line),
                  "recorded %d frames (%.2f s), %lld dropped; capture -> display latency median %.1f ms, worst "
                  "%.1f ms (last %zu shown)",
                  p.recording->frame_count(), p.recording->duration_s(), static_cast<long long>(p.Dropped()),
                  p.latency.MedianMs(), p.latency.WorstMs(), p.latency.size());
    log_.Info(line);
  }
  while (!p.shown_times.empty() && now - p.shown_times.front() > std::chrono::seconds(1)) p.shown_times.pop_front();
  if (results.empty()) return;
  for (size_t i = 0; i < results.size(); ++i) p.shown_times.push_back(now);
  PerformOutput& out = results.back();  // the newest goes on the face
  SetPose(perform::ToStdVector(out.frame.dofs), out.frame.positions_mm);
  // Capture -> display: the face drawn after this poll shows it.
  const double latency_ms = 1e3 * (perform::SteadyClockNowS() - out.frame.capture_time_s);
  if (!p.first_result_logged) {
    p.first_result_logged = true;
    char line[160];
    std::snprintf(line, sizeof(line),
                  "performing: first frame on the face %.1f ms after capture (map %.2f, IK %.2f, deform %.2f ms)",
                  latency_ms, out.frame.timings.map_ms, out.frame.timings.ik_ms, out.frame.timings.deform_ms);
    log_.Info(line);
  }
  p.latency.Add(latency_ms);
  if (p.recording && !p.recording->frames.empty()) recording_.shown_frame = p.recording->frame_count() - 1;
  p.current = std::move(out);
}

JobHandle Session::Export(ExportKind kind, const ExportOptions& options) {
  const std::string path = ExportPath(options, kind);
  const std::string name = std::string("Export ") + ExportKindName(kind) + " to " + fs::path(path).filename().string();
  if (!recording_.recording || recording_.recording->frames.empty()) {
    exports_.last[static_cast<int>(kind)] = {jobs_.Finished(name, "nothing recorded to export"), path, "", {}};
    ++exports_.revision;
    return exports_.last[static_cast<int>(kind)].job;
  }
  // A copy: a live recording keeps growing on the polling thread while the job writes.
  auto rec = std::make_shared<const PerformanceRecording>(*recording_.recording);
  std::shared_ptr<const face::FaceModel> model = face_.model;
  const auto neutral =
      mapping_.names == rec->marker_names ? mapping_.neutral_in_head_mm : std::vector<Eigen::Vector3d>{};
  auto summary = std::make_shared<ExportReport>();
  ExportsPart::Outcome& last = exports_.last[static_cast<int>(kind)];
  last.path = path;
  last.summary.clear();
  last.report = {};
  last.job = jobs_.Submit(
      name, [=](JobContext& context) { *summary = WriteExport(kind, *rec, model.get(), neutral, options, context); },
      [this, kind, path, summary] {
        exports_.last[static_cast<int>(kind)].summary = summary->summary;
        exports_.last[static_cast<int>(kind)].report = *summary;
        ++exports_.revision;
        log_.Info("exported " + path + ": " + summary->summary);
      });
  ++exports_.revision;
  return last.job;
}

}  // namespace facecap::session
