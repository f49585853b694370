#include "app/studio/perform_step.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "app/studio/studio_state.h"
#include "facecap/core/error.h"
#include "facecap/perform/face_ik_model.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;
const ImVec4 kHeading(0.6f, 0.8f, 1.f, 1.f);
const Eigen::Vector4f kTargetColour(0.2f, 0.85f, 1.f, 1.f);

perform::PipelineOptions PipelineOptionsFor(const PerformStepState& p) {
  perform::PipelineOptions o;
  o.ik.solver = p.solver == 1 ? perform::IkSolverKind::kJacobianTranspose : perform::IkSolverKind::kDampedLeastSquares;
  // Physical mode: the worker solves the IK only; the Face step's tissue integrates the skin at 60 Hz.
  o.deform_full_mesh = !p.physical;
  return o;
}

std::shared_ptr<PerformanceRecording> NewRecording(const Studio& studio) {
  auto r = std::make_shared<PerformanceRecording>();
  const face::FaceModel& model = *studio.face_step.model;
  for (int d = 0; d < model.DofCount(); ++d) r->dof_names.push_back(model.DofName(d));
  r->marker_names = studio.map.names;
  const bool live = studio.map.source == MarkerSource::kLive;
  r->source = live ? "live" : (studio.map.take ? studio.map.take->source : "take");
  r->rate_hz = !live && studio.map.take ? studio.map.take->rate_hz : 30.0;
  return r;
}

// The frame as the recording keeps it. When the pipeline estimated no expression and `face` is
// given (UI thread only), it is estimated from the Face step's model.
RecordedFrame ToRecorded(const PerformOutput& out, const FaceStepState* face = nullptr) {
  RecordedFrame r;
  r.index = out.frame.index;
  r.time_s = out.frame.time_s;
  r.dofs = perform::ToStdVector(out.frame.dofs);
  r.markers_in_head_mm = out.markers_in_head_mm;
  r.targets_mm = out.frame.targets_mm;
  r.residual_mm = out.frame.residual_mm;
  r.ik_rms_mm = out.frame.ik.rms_residual_mm;
  r.ik_iterations = out.frame.ik.iterations;
  if (out.frame.expression)
    r.expression = *out.frame.expression;
  else if (face && face->model && !face->expressions.empty())
    r.expression = face::EstimateExpression(face->model->rig(), face->expressions, r.dofs);
  return r;
}

// The Face step shows the tissue when physical; the geometric face is drawn from our results.
void SyncFaceMode(Studio& studio) {
  FaceStepState& f = studio.face_step;
  if (f.physical == studio.perform.physical) return;
  f.physical = studio.perform.physical;
  if (f.physical && !f.tissue && f.model) f.tissue = std::make_unique<face::TissueModel>(*f.model);
  f.dofs_dirty = true;
}

// Shows a performed frame on the face.
void ShowOutput(Studio& studio, const PerformOutput& out) {
  FaceStepState& f = studio.face_step;
  f.dofs = perform::ToStdVector(out.frame.dofs);
  if (!studio.perform.physical && out.frame.positions_mm.size() == studio.face.positions_mm.size()) {
    studio.face.positions_mm = out.frame.positions_mm;
    ComputeVertexNormals(studio.face.positions_mm, studio.face.rest.triangles, &studio.face.normals);
    studio.face.geometry_dirty = true;
  } else {
    f.dofs_dirty = true;
  }
}

// Shows recorded frame k on the face (the Face step deforms it).
void ShowRecorded(Studio& studio, int k) {
  PerformStepState& p = studio.perform;
  if (!p.recording || p.recording->frames.empty() || !studio.face_step.model) return;
  k = std::clamp(k, 0, p.recording->frame_count() - 1);
  p.timeline_frame = k;
  if (p.shown_recorded == k) return;
  p.shown_recorded = k;
  const RecordedFrame& r = p.recording->frames[k];
  if (static_cast<int>(r.dofs.size()) != studio.face_step.model->DofCount()) return;
  studio.face_step.dofs = r.dofs;
  studio.face_step.dofs_dirty = true;
}

// Rebuilds the worker when what it is built from changed. Returns false (with the reason) when it cannot run.
bool EnsureWorker(Studio& studio, std::string* why) {
  PerformStepState& p = studio.perform;
  const MapStepState& m = studio.map;
  if (!studio.face_step.model) return *why = "the face has no muscle rig yet (Face or Map step)", false;
  if (!MapReady(studio)) return *why = "map the markers first: pairs and a fitted RBF (Map step)", false;
  if (p.worker && p.worker_revision == m.revision && p.worker_solver == p.solver && p.worker_physical == p.physical &&
      p.worker_face == studio.face_step.model.get())
    return true;
  p.worker.reset();
  try {
    PerformConfig config;
    config.face = studio.face_step.model;
    config.correspondences = m.correspondences;
    config.rbf = *m.rbf;
    config.neutral_in_head_mm = m.neutral_in_head_mm;
    config.options = PipelineOptionsFor(p);
    config.options.expressions = studio.face_step.expressions;
    p.worker = std::make_unique<PerformWorker>(std::move(config));
  } catch (const std::exception& e) {
    *why = e.what();
    p.worker_revision = m.revision;  // do not retry every frame with the same input
    p.worker_solver = p.solver;
    p.worker_physical = p.physical;
    p.worker_face = studio.face_step.model.get();
    studio.log.Error(std::string("performance pipeline: ") + e.what());
    return false;
  }
  p.worker_revision = m.revision;
  p.worker_solver = p.solver;
  p.worker_physical = p.physical;
  p.worker_face = studio.face_step.model.get();
  p.dropped_at_start = 0;
  return true;
}

void StartRun(Studio& studio) {
  PerformStepState& p = studio.perform;
  std::string why;
  if (!EnsureWorker(studio, &why)) {
    studio.log.Warning("cannot perform: " + why);
    return;
  }
  p.running = true;
  p.playing = false;
  p.take_clock_s = 0;
  p.take_frame = -1;
  p.last_live_frame = -1;
  p.dropped_at_start = p.worker->dropped();
  p.latency.Clear();
  p.first_result_logged = false;
  p.last_tick = PerformClock::now();
  if (p.record) {
    p.recording = NewRecording(studio);
    p.shown_recorded = -1;
  }
}

void StopRun(Studio& studio) {
  PerformStepState& p = studio.perform;
  p.running = false;
  p.draining_frames = 30;  // the worker's last frames still arrive; the report follows them
}

// Reports the recording once the frames still in the worker after Stop have arrived.
void ReportRecording(Studio& studio) {
  PerformStepState& p = studio.perform;
  const int64_t dropped = p.worker ? p.worker->dropped() - p.dropped_at_start : 0;
  if (p.recording && p.record) {
    char line[220];
    std::snprintf(line, sizeof(line), "recorded %d frames (%.2f s), %lld dropped; capture -> display latency median %.1f ms, "
                  "worst %.1f ms (last %zu shown)", p.recording->frame_count(), p.recording->duration_s(),
                  static_cast<long long>(dropped), p.latency.MedianMs(), p.latency.WorstMs(), p.latency.size());
    studio.log.Info(line);
  }
}

// The whole take through a fresh pipeline, as fast as it goes, into a new recording.
void SubmitProcessTake(Studio& studio) {
  PerformStepState& p = studio.perform;
  const MapStepState& m = studio.map;
  if (!m.take || !studio.face_step.model || !MapReady(studio)) return;
  p.processing = true;
  auto take = m.take;
  auto recording = NewRecording(studio);
  std::shared_ptr<const face::FaceModel> model = studio.face_step.model;
  const auto expressions = studio.face_step.expressions;
  const auto corr = m.correspondences;
  const auto rbf = *m.rbf;
  const auto neutral = m.neutral_in_head_mm;
  perform::PipelineOptions options = PipelineOptionsFor(p);
  options.expressions = studio.face_step.expressions;
  options.deform_full_mesh = false;  // the recording keeps contractions; the face is deformed when shown
  studio.jobs.Submit(
      "Perform the take",
      [=](JobContext& context) {
        perform::PerformancePipeline pipeline(*model, corr, rbf, neutral, options);
        for (int f = 0; f < take->frame_count() && !context.cancelled; ++f) {
          PerformOutput out;
          out.frame = pipeline.Process(take->in_head_mm[f], take->frame_numbers[f], take->times_s[f]);
          out.markers_in_head_mm = take->in_head_mm[f];
          recording->frames.push_back(ToRecorded(out));
          context.progress = static_cast<float>(f + 1) / take->frame_count();
        }
      },
      [&studio, recording] {
        PerformStepState& s = studio.perform;
        s.processing = false;
        s.recording = recording;
        s.shown_recorded = -1;
        double rms = 0;
        int n = 0;
        for (const auto& f : recording->frames)
          if (std::isfinite(f.ik_rms_mm)) rms += f.ik_rms_mm * f.ik_rms_mm, ++n;
        char line[160];
        std::snprintf(line, sizeof(line), "performed %d frames: IK residual %.3f mm RMS", recording->frame_count(),
                      n ? std::sqrt(rms / n) : 0.0);
        studio.log.Info(line);
        ShowRecorded(studio, s.start_frame >= 0 ? s.start_frame : 0);
        s.start_frame = -1;
      });
}

void FeedWorker(Studio& studio) {
  PerformStepState& p = studio.perform;
  const auto now = PerformClock::now();
  const double dt = std::chrono::duration<double>(now - p.last_tick).count();
  p.last_tick = now;
  if (studio.map.source == MarkerSource::kLive) {
    const TrackedMarkers& tm = studio.markers;
    if (tm.frame_index == p.last_live_frame || tm.frame_index < 0) return;
    p.last_live_frame = tm.frame_index;
    if (tm.in_head_mm.size() != studio.map.names.size()) return;
    // The camera frame's capture time (host clock); unknown (no source clock seen): now.
    const double captured_s = std::isfinite(tm.capture_time_s) ? tm.capture_time_s : perform::SteadyClockNowS();
    p.worker->Submit({tm.frame_index, tm.time_s, tm.in_head_mm, captured_s, false});
    return;
  }
  const auto& take = studio.map.take;
  if (!take || take->frame_count() == 0) return;
  p.take_clock_s += dt * p.speed;
  const double t = take->times_s.front() + p.take_clock_s;
  int f = static_cast<int>(std::upper_bound(take->times_s.begin(), take->times_s.end(), t) - take->times_s.begin()) - 1;
  f = std::max(f, 0);
  if (f >= take->frame_count() - 1 && p.take_frame >= take->frame_count() - 1) {
    if (p.loop) {
      p.take_clock_s = 0;
      p.take_frame = -1;
    } else {
      StopRun(studio);
    }
    return;
  }
  if (f == p.take_frame) return;
  // Every camera frame since the last UI frame, in order (the worker drops what it cannot keep up with).
  const bool reset = p.take_frame < 0 || f < p.take_frame;
  const int first = p.take_frame < 0 ? 0 : (f < p.take_frame ? f : p.take_frame + 1);
  for (int k = first; k <= f; ++k)
    p.worker->Submit({take->frame_numbers[k], take->times_s[k], take->in_head_mm[k], perform::SteadyClockNowS(),
                      reset && k == first});  // a marker take's frame is "captured" when it is emitted
  p.take_frame = f;
}

void ReceiveResults(Studio& studio) {
  PerformStepState& p = studio.perform;
  if (!p.worker) return;
  const std::string error = p.worker->TakeError();
  if (!error.empty()) studio.log.Error("performing: " + error);
  std::vector<PerformOutput> results = p.worker->TakeResults();
  if (p.record && (p.running || p.draining_frames > 0) && p.recording)
    for (const PerformOutput& out : results) p.recording->frames.push_back(ToRecorded(out, &studio.face_step));
  if (p.draining_frames > 0 && --p.draining_frames == 0) ReportRecording(studio);
  if (results.empty()) return;
  const auto now = PerformClock::now();
  for (size_t i = 0; i < results.size(); ++i) p.shown_times.push_back(now);
  PerformOutput& out = results.back();  // the newest goes on the face
  ShowOutput(studio, out);
  // Capture -> display: the face drawn this UI frame shows it.
  const double latency_ms = 1e3 * (perform::SteadyClockNowS() - out.frame.capture_time_s);
  if (!p.first_result_logged) {
    p.first_result_logged = true;
    char line[140];
    std::snprintf(line, sizeof(line), "performing: first frame on the face %.1f ms after capture (map %.2f, IK %.2f, deform %.2f ms)",
                  latency_ms, out.frame.timings.map_ms, out.frame.timings.ik_ms, out.frame.timings.deform_ms);
    studio.log.Info(line);
  }
  p.latency.Add(latency_ms);
  if (p.recording && !p.recording->frames.empty()) {
    p.timeline_frame = p.recording->frame_count() - 1;
    p.shown_recorded = p.timeline_frame;
  }
  p.current = std::move(out);
}

// The frame whose IK targets and residuals the panel and overlay show.
const RecordedFrame* ShownFrame(const Studio& studio) {
  const PerformStepState& p = studio.perform;
  if (!p.recording || p.recording->frames.empty()) return nullptr;
  return &p.recording->frames[std::clamp(p.timeline_frame, 0, p.recording->frame_count() - 1)];
}

void DrawTargetsOverlay(Studio& studio, OverlayRenderer& overlay) {
  const RecordedFrame* r = ShownFrame(studio);
  std::vector<Eigen::Vector3d> targets;
  std::vector<double> residual;
  if (studio.perform.running && studio.perform.current) {
    targets = studio.perform.current->frame.targets_mm;
    residual = studio.perform.current->frame.residual_mm;
  } else if (r) {
    targets = r->targets_mm;
    residual = r->residual_mm;
  }
  const auto& corr = studio.map.correspondences;
  const auto& positions = studio.face.positions_mm;
  for (size_t i = 0; i < targets.size() && i < static_cast<size_t>(corr.marker_count()); ++i) {
    if (!targets[i].allFinite()) continue;
    const Eigen::Vector3f t = targets[i].cast<float>();
    // Residual colour: cyan when on target, towards red at 2 mm.
    const float e = i < residual.size() && std::isfinite(residual[i]) ? std::min(1.f, static_cast<float>(residual[i]) / 2.f) : 0.f;
    const Eigen::Vector4f c(kTargetColour[0] + e * (1.f - kTargetColour[0]), kTargetColour[1] * (1.f - 0.7f * e),
                            kTargetColour[2] * (1.f - e), 1.f);
    overlay.Point(t, c, 8.f);
    if (const auto v = corr.VertexOf(static_cast<int>(i)); v && *v < static_cast<int>(positions.size()))
      overlay.Line(t, positions[*v], c);
  }
}

void DrawStats(Studio& studio) {
  PerformStepState& p = studio.perform;
  const auto now = PerformClock::now();
  while (!p.shown_times.empty() && now - p.shown_times.front() > std::chrono::seconds(1)) p.shown_times.pop_front();
  p.fps = static_cast<double>(p.shown_times.size());
  const int64_t dropped = p.worker ? p.worker->dropped() - p.dropped_at_start : 0;
  if (ImGui::BeginTable("stats", 4, ImGuiTableFlags_BordersInnerV)) {
    ImGui::TableNextColumn();
    ImGui::TextDisabled("face fps");
    ImGui::Text("%.0f", p.running ? p.fps : 0.0);
    ImGui::TableNextColumn();
    ImGui::TextDisabled("dropped");
    ImGui::Text("%lld", static_cast<long long>(dropped));
    ImGui::TableNextColumn();
    ImGui::TextDisabled("latency");
    if (p.latency.empty()) ImGui::TextDisabled("-");
    else ImGui::Text("%.1f ms", p.latency.MedianMs());
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("capture timestamp -> face on screen, median and worst of the last %zu shown frames%s", p.latency.size(),
                        studio.map.source == MarkerSource::kLive
                            ? (studio.preview.clock.SourceIsHostClock() ? " (the camera stamps on the host clock)"
                                                                        : " (the source's clock mapped by its soonest frame)")
                            : " (a marker take: from when its frame is emitted)");
    ImGui::TableNextColumn();
    ImGui::TextDisabled("UI fps");
    ImGui::Text("%.0f", ImGui::GetIO().Framerate);
    ImGui::EndTable();
  }
  if (!p.latency.empty()) {
    ImGui::TextDisabled("latency median %.1f, worst %.1f ms", p.latency.MedianMs(), p.latency.WorstMs());
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("capture timestamp -> face on screen, over the last %zu shown frames", p.latency.size());
  }
  if (p.current) {
    const auto& t = p.current->frame.timings;
    ImGui::TextDisabled("map %.2f  IK %.2f  deform %.2f ms", t.map_ms, t.ik_ms, t.deform_ms);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("the last frame's stages on the worker; IK %d iterations, %d markers used",
                        p.current->frame.ik.iterations, p.current->frame.markers_used);
  }
}

void DrawTimeline(Studio& studio) {
  PerformStepState& p = studio.perform;
  ImGui::Separator();
  ImGui::TextColored(kHeading, "Recording");
  if (!p.recording || p.recording->frames.empty()) {
    ImGui::TextDisabled("Nothing recorded yet: Run with Record on, or Process the whole take.");
    return;
  }
  const PerformanceRecording& rec = *p.recording;
  const bool disabled = p.running;
  if (disabled) ImGui::BeginDisabled();
  if (ImGui::Button(p.playing ? "Pause" : "Play", ImVec2(60, 0))) {
    p.playing = !p.playing;
    if (p.playing) {
      if (p.timeline_frame >= rec.frame_count() - 1) p.timeline_frame = 0;
      p.play_clock_s = rec.frames[p.timeline_frame].time_s - rec.frames.front().time_s;
      p.last_tick = PerformClock::now();
    }
  }
  ImGui::SameLine();
  ImGui::SetNextItemWidth(-1);
  int k = p.timeline_frame;
  char fmt[64];
  std::snprintf(fmt, sizeof(fmt), "frame %%d / %d  %.2f s", rec.frame_count() - 1,
                rec.frames[std::clamp(k, 0, rec.frame_count() - 1)].time_s);
  if (ImGui::SliderInt("##timeline", &k, 0, rec.frame_count() - 1, fmt)) {
    p.playing = false;
    ShowRecorded(studio, k);
  }
  if (disabled) ImGui::EndDisabled();
  ImGui::SetNextItemWidth(90);
  ImGui::SliderFloat("Speed", &p.speed, 0.1f, 2.f, "%.1fx");
  ImGui::SameLine();
  ImGui::Checkbox("Loop", &p.loop);
  ImGui::SameLine();
  ImGui::TextDisabled("%.1f s, IK %.2f mm", rec.duration_s(), ShownFrame(studio)->ik_rms_mm);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("%d frames; RMS marker residual after IK at this frame", rec.frame_count());
}

void DrawExpression(Studio& studio) {
  const RecordedFrame* r = ShownFrame(studio);
  face::ExpressionEstimate e;
  if (studio.perform.running && studio.perform.current && studio.perform.current->frame.expression)
    e = *studio.perform.current->frame.expression;
  else if (r)
    e = r->expression;
  else
    return;
  ImGui::Separator();
  ImGui::TextColored(kHeading, "Expression");
  ImGui::SameLine();
  ImGui::Text("%s", e.name.c_str());
  ImGui::SameLine();
  ImGui::TextDisabled("intensity %.2f", e.intensity);
  char overlay[64];
  std::snprintf(overlay, sizeof(overlay), "confidence %.0f%%", 100.0 * e.confidence);
  ImGui::ProgressBar(static_cast<float>(e.confidence), ImVec2(-1, 0), overlay);
  if (!e.runner_up.empty() && ImGui::IsItemHovered()) ImGui::SetTooltip("runner-up: %s", e.runner_up.c_str());
}

void DrawCurves(Studio& studio) {
  PerformStepState& p = studio.perform;
  if (!p.recording || p.recording->frames.empty()) return;
  const PerformanceRecording& rec = *p.recording;
  const int dofs = static_cast<int>(rec.dof_names.size());
  if (static_cast<int>(p.plot_dof.size()) != dofs || !p.plot_chosen) {
    // Start with the four DOFs that move most.
    p.plot_dof.assign(dofs, false);
    std::vector<std::pair<double, int>> range;
    for (int d = 0; d < dofs; ++d) {
      double lo = 1e9, hi = -1e9;
      for (const auto& f : rec.frames) lo = std::min(lo, f.dofs[d]), hi = std::max(hi, f.dofs[d]);
      range.push_back({hi - lo, d});
    }
    std::sort(range.rbegin(), range.rend());
    for (int i = 0; i < std::min(4, dofs); ++i) p.plot_dof[range[i].second] = true;
  }
  ImGui::Separator();
  ImGui::TextColored(kHeading, "Contraction curves");
  ImGui::SameLine();
  if (ImGui::SmallButton("Muscles...")) ImGui::OpenPopup("dof_pick");
  if (ImGui::BeginPopup("dof_pick")) {
    for (int d = 0; d < dofs; ++d) {
      bool on = p.plot_dof[d];
      if (ImGui::Checkbox(rec.dof_names[d].c_str(), &on)) {
        p.plot_dof[d] = on;
        p.plot_chosen = true;
      }
    }
    ImGui::EndPopup();
  }
  std::vector<float> values(rec.frame_count());
  for (int d = 0; d < dofs; ++d) {
    if (!p.plot_dof[d]) continue;
    const bool jaw = d == dofs - 1;
    for (int f = 0; f < rec.frame_count(); ++f)
      values[f] = static_cast<float>(jaw ? rec.frames[f].dofs[d] * 180.0 / M_PI : rec.frames[f].dofs[d]);
    const float now = values[std::clamp(p.timeline_frame, 0, rec.frame_count() - 1)];
    char overlay[96];
    std::snprintf(overlay, sizeof(overlay), jaw ? "%s  %.1f deg" : "%s  %.2f", rec.dof_names[d].c_str(), now);
    const float lo = jaw ? -2.f : 0.f;
    const float hi = jaw ? std::max(5.f, *std::max_element(values.begin(), values.end())) : 1.f;
    ImGui::PlotLines(("##c" + std::to_string(d)).c_str(), values.data(), rec.frame_count(), 0, overlay, lo, hi,
                     ImVec2(ImGui::GetContentRegionAvail().x, 40));
    // The timeline cursor.
    const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
    const float x = a.x + (b.x - a.x) * (rec.frame_count() > 1 ? static_cast<float>(p.timeline_frame) / (rec.frame_count() - 1) : 0.f);
    ImGui::GetWindowDrawList()->AddLine(ImVec2(x, a.y), ImVec2(x, b.y), IM_COL32(255, 215, 60, 200), 1.5f);
  }
}

void DrawResiduals(Studio& studio) {
  const RecordedFrame* r = ShownFrame(studio);
  std::vector<double> residual;
  if (studio.perform.running && studio.perform.current) residual = studio.perform.current->frame.residual_mm;
  else if (r) residual = r->residual_mm;
  if (residual.empty()) return;
  if (!ImGui::CollapsingHeader("IK residual per marker", ImGuiTreeNodeFlags_DefaultOpen)) return;
  for (size_t i = 0; i < residual.size() && i < studio.map.names.size(); ++i) {
    char text[64];
    if (std::isfinite(residual[i])) std::snprintf(text, sizeof(text), "%.3f mm", residual[i]);
    else std::snprintf(text, sizeof(text), "not tracked");
    ImGui::SetNextItemWidth(120);
    ImGui::TextUnformatted(studio.map.names[i].c_str());
    ImGui::SameLine(120);
    ImGui::ProgressBar(std::isfinite(residual[i]) ? std::min(1.f, static_cast<float>(residual[i]) / 1.f) : 0.f,
                       ImVec2(-1, 0), text);
  }
  ImGui::TextDisabled("bars full at 1 mm");
}

}  // namespace

bool PerformBusy(const Studio& studio) {
  const PerformStepState& p = studio.perform;
  return p.start_frame >= 0 || p.processing || p.auto_run || (p.auto_running && (p.running || p.draining_frames > 0));
}

void TickPerformStep(Studio& studio) {
  PerformStepState& p = studio.perform;
  if (p.processing && !studio.jobs.Busy()) {  // failed (logged)
    p.processing = false;
    p.start_frame = -1;
  }
  if (!studio.face_step.model) return;
  if (studio.step == Step::kPerform || p.running) SyncFaceMode(studio);
  // Start-up automation: process the take once the Map step is ready.
  if (p.start_frame >= 0 && !p.processing && !MapBusy(studio) && MapReady(studio) && studio.map.take) SubmitProcessTake(studio);
  if (p.start_frame >= 0 && !MapBusy(studio) && !MapReady(studio) && !studio.jobs.Busy()) p.start_frame = -1;
  if (p.auto_run && !MapBusy(studio) && MapReady(studio) &&
      (studio.map.take || studio.map.source == MarkerSource::kLive)) {
    p.auto_run = false;
    StartRun(studio);
    p.auto_running = p.running && studio.map.source == MarkerSource::kTake;  // a live run never ends
  } else if (p.auto_run && !MapBusy(studio) && !studio.jobs.Busy() && !studio.map.auto_await_live) {
    p.auto_run = false;  // nothing to run (logged)
  }
  if (p.running) {
    std::string why;
    if (!EnsureWorker(studio, &why)) {
      studio.log.Warning("performance stopped: " + why);
      p.running = false;
    } else {
      FeedWorker(studio);
    }
  }
  ReceiveResults(studio);
  if (!p.running && p.playing && p.recording && !p.recording->frames.empty()) {
    const auto now = PerformClock::now();
    p.play_clock_s += std::chrono::duration<double>(now - p.last_tick).count() * p.speed;
    p.last_tick = now;
    const auto& frames = p.recording->frames;
    const double t = frames.front().time_s + p.play_clock_s;
    int k = static_cast<int>(std::upper_bound(frames.begin(), frames.end(), t,
                                              [](double v, const RecordedFrame& f) { return v < f.time_s; }) -
                             frames.begin()) - 1;
    if (k >= p.recording->frame_count() - 1) {
      k = p.recording->frame_count() - 1;
      if (p.loop) p.play_clock_s = 0;
      else p.playing = false;
    }
    ShowRecorded(studio, std::max(0, k));
  }
}

void DrawPerformStep(Studio& studio) {
  PerformStepState& p = studio.perform;
  const MapStepState& m = studio.map;
  ImGui::TextColored(kHeading, "Source");
  if (m.source == MarkerSource::kLive) {
    ImGui::Text("Track step, live (%zu markers)", studio.markers.names.size());
  } else if (m.take) {
    ImGui::Text("%s, %d frames at %.0f Hz", m.take->source == "synthetic" ? "synthetic take" : fs::path(m.take->source).filename().string().c_str(),
                m.take->frame_count(), m.take->rate_hz);
  } else {
    ImGui::TextDisabled("No markers: load a take or go live in the Map step");
  }
  std::string why;
  const bool ready = studio.face_step.model && MapReady(studio);
  if (!ready) {
    if (!studio.face_step.model) why = "the face has no muscle rig yet";
    else why = "map the markers first (pairs and a fitted RBF)";
    ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "%s", why.c_str());
  }

  ImGui::Separator();
  ImGui::TextColored(kHeading, "Solver");
  if (p.running) ImGui::BeginDisabled();
  const char* solvers[] = {"Damped least squares (default)", "Jacobian transpose (paper, Alg. 2)"};
  ImGui::SetNextItemWidth(-1);
  ImGui::Combo("##solver", &p.solver, solvers, 2);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("DLS: all muscles and the jaw at once (bounded Levenberg-Marquardt), warm-started.\n"
                      "JT: the paper's Algorithm 2 as written, the baseline; many more iterations.");
  if (ImGui::RadioButton("Geometric", !p.physical)) p.physical = false;
  ImGui::SameLine();
  if (ImGui::RadioButton("Physical (tissue)", p.physical)) p.physical = true;
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("The solved contractions drive the layered skin simulation");
  if (p.running) ImGui::EndDisabled();

  ImGui::Separator();
  ImGui::TextColored(kHeading, "Perform");
  if (!ready) ImGui::BeginDisabled();
  if (!p.running) {
    if (ImGui::Button("Run", ImVec2(90, 0))) StartRun(studio);
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
      ImGui::SetTooltip("Stream the markers through map -> IK -> deform on a worker, at the source's rate");
  } else if (ImGui::Button("Stop", ImVec2(90, 0))) {
    StopRun(studio);
  }
  ImGui::SameLine();
  ImGui::Checkbox("Record", &p.record);
  ImGui::SameLine();
  const bool can_process = ready && m.source == MarkerSource::kTake && m.take && !p.processing && !p.running;
  if (!can_process) ImGui::BeginDisabled();
  if (ImGui::Button(p.processing ? "Processing..." : "Process take")) SubmitProcessTake(studio);
  if (!can_process) ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("Perform every frame of the take as fast as possible into a new recording");
  if (!ready) ImGui::EndDisabled();
  DrawStats(studio);

  DrawTimeline(studio);
  DrawExpression(studio);
  DrawCurves(studio);
  DrawResiduals(studio);
  studio.viewport_hooks.overlay = [&studio](OverlayRenderer& overlay) { DrawTargetsOverlay(studio, overlay); };
}

}  // namespace facecap::app
