#include "app/studio/perform_step.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "app/studio/studio_state.h"
#include "app/studio/widgets.h"
#include "facecap/core/error.h"
#include "facecap/perform/rom_take.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;
using namespace widgets;
using session::MarkerSource;
const Eigen::Vector4f kTargetColour(0.2f, 0.85f, 1.f, 1.f);
constexpr EnumChoice<perform::IkSolverKind> kSolvers[] = {
    {perform::IkSolverKind::kDampedLeastSquares, "Damped least squares (default)"},
    {perform::IkSolverKind::kJacobianTranspose, "Jacobian transpose (paper, Alg. 2)"}};
constexpr EnumChoice<perform::DeformMode> kModes[] = {{perform::DeformMode::kGeometric, "Geometric"},
                                                      {perform::DeformMode::kPhysical, "Physical (tissue)"}};

constexpr EnumChoice<stream::StreamFormat> kStreamFormats[] = {
    {stream::StreamFormat::kVmc, "VMC (perfect sync)",
     "VSeeFace, Warudo, VNyan: /VMC/Ext/Blend/Val per ARKit channel, the head bone"},
    {stream::StreamFormat::kFacecap, "facecap",
     "/facecap/muscle/*, jaw, head, markers, frame number and capture time"}};

const session::PerformanceRecording* Recording(const Studio& studio) {
  const auto& rec = studio.session.recording().recording;
  return rec && !rec->frames.empty() ? rec.get() : nullptr;
}

// The frame whose IK targets and residuals the panel and overlay show.
const session::RecordedFrame* ShownFrame(const Studio& studio) {
  const session::PerformanceRecording* rec = Recording(studio);
  if (!rec) return nullptr;
  return &rec->frames[std::clamp(studio.session.recording().shown_frame, 0, rec->frame_count() - 1)];
}

// The newest live result while running (else the recorded frame shows).
const session::PerformOutput* Live(const Studio& studio) {
  const session::PerformRun& run = studio.session.run();
  return run.running && run.current ? &*run.current : nullptr;
}

void DrawTargetsOverlay(Studio& studio, OverlayRenderer& overlay) {
  const session::RecordedFrame* r = ShownFrame(studio);
  std::vector<Eigen::Vector3d> targets;
  std::vector<double> residual;
  if (const session::PerformOutput* live = Live(studio)) {
    targets = live->frame.targets_mm;
    residual = live->frame.residual_mm;
  } else if (r) {
    targets = r->targets_mm;
    residual = r->residual_mm;
  }
  const auto& corr = studio.session.mapping().correspondences;
  const auto& positions = studio.face.positions_mm;
  for (size_t i = 0; i < targets.size() && i < static_cast<size_t>(corr.marker_count()); ++i) {
    if (!targets[i].allFinite()) continue;
    const Eigen::Vector3f t = targets[i].cast<float>();
    // Residual colour: cyan when on target, towards red at 2 mm.
    const float e =
        i < residual.size() && std::isfinite(residual[i]) ? std::min(1.f, static_cast<float>(residual[i]) / 2.f) : 0.f;
    const Eigen::Vector4f c(kTargetColour[0] + e * (1.f - kTargetColour[0]), kTargetColour[1] * (1.f - 0.7f * e),
                            kTargetColour[2] * (1.f - e), 1.f);
    overlay.Point(t, c, 8.f);
    if (const auto v = corr.VertexOf(static_cast<int>(i)); v && *v < static_cast<int>(positions.size()))
      overlay.Line(t, positions[*v], c);
  }
}

void DrawStats(Studio& studio) {
  const session::PerformRun& p = studio.session.run();
  const int64_t dropped = p.Dropped();
  if (ImGui::BeginTable("stats", 4, ImGuiTableFlags_BordersInnerV)) {
    ImGui::TableNextColumn();
    ImGui::TextDisabled("face fps");
    ImGui::Text("%.0f", p.FacesPerSecond());
    ImGui::TableNextColumn();
    ImGui::TextDisabled("dropped");
    ImGui::Text("%lld", static_cast<long long>(dropped));
    ImGui::TableNextColumn();
    ImGui::TextDisabled("latency");
    if (p.latency.empty())
      ImGui::TextDisabled("-");
    else
      ImGui::Text("%.1f ms", p.latency.MedianMs());
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip(
          "capture timestamp -> face on screen, median and worst of the last %zu shown frames%s", p.latency.size(),
          studio.session.mapping().source == MarkerSource::kLive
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

// The live link: every frame the run performs leaves as one OSC bundle (Session::StartStream).
void DrawStream(Studio& studio) {
  PerformStepState& p = studio.perform;
  session::Session& session = studio.session;
  const session::StreamingPart& s = session.streaming();
  Heading("Stream");
  bool on = s.on();
  if (ImGui::Checkbox("Stream", &on)) {
    if (on) {
      session::StreamRequest request;
      request.host = p.stream_host;
      request.port = p.stream_port;
      request.format = p.stream_format;
      session.StartStream(request);
    } else {
      session.StopStream();
    }
  }
  Tip("Send every performed frame over OSC/UDP (one bundle per frame) while the run goes");
  {
    Disabled off(s.on());
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1);
    EnumCombo("##format", &p.stream_format, kStreamFormats);
    ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x * 0.6f);
    ImGui::InputText("##host", p.stream_host, sizeof(p.stream_host));
    Tip("Host name or address of the receiver");
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1);
    if (ImGui::InputInt("##port", &p.stream_port, 0)) p.stream_port = std::clamp(p.stream_port, 0, 65535);
    Tip("UDP port of the receiver (VSeeFace / Warudo: 39539)");
  }
  if (!s.error.empty()) ImGui::TextColored(kBad, "%s", s.error.c_str());
  if (!s.on() && s.stats.frames_sent == 0) return;
  const stream::StreamStats& st = s.stats;
  if (ImGui::BeginTable("stream_stats", 3, ImGuiTableFlags_BordersInnerV)) {
    ImGui::TableNextColumn();
    ImGui::TextDisabled("packets/s");
    ImGui::Text("%.0f", session.run().running ? st.packets_per_s : 0.0);
    ImGui::TableNextColumn();
    ImGui::TextDisabled("send latency");
    if (std::isfinite(st.latency_median_ms))
      ImGui::Text("%.1f / %.1f ms", st.latency_median_ms, st.latency_p95_ms);
    else
      ImGui::TextDisabled("-");
    Tip("capture timestamp -> bundle sent (from the Perform worker's thread, the moment each frame is solved), "
        "median / 95th percentile over the last 600 packets");
    ImGui::TableNextColumn();
    ImGui::TextDisabled("sent");
    ImGui::Text("%lld", static_cast<long long>(st.frames_sent));
    char tip[96];
    std::snprintf(tip, sizeof(tip), "bundles sent; %lld send errors, %.1f kB", static_cast<long long>(st.send_errors),
                  st.bytes_sent / 1e3);
    Tip(tip);
    ImGui::EndTable();
  }
  if (session.mapping().source == MarkerSource::kLive && session.run().running) {
    const int64_t direct = session.live_feed()->forwarded();
    ImGui::TextDisabled("live path: %lld frames straight from the tracker's thread", static_cast<long long>(direct));
    Tip("capture thread -> tracker -> Perform worker -> OSC, without waiting for the UI (session/live_feed.h)");
  }
  if (session.character().loaded())
    ImGui::TextDisabled("blend channels: the character's %zu own blendshapes, by name",
                        session.character().character->target_names.size());
  if (!st.last_error.empty()) ImGui::TextColored(kBad, "send: %s", st.last_error.c_str());
  if (s.on() && !session.run().running) ImGui::TextDisabled("Run to stream the performed frames");
}

// The per-actor rig calibration (issue 12): the Map step's take as a range-of-motion take, its
// holds found or typed, fitted on a worker; the residual over the holds before and after.
void StartActorFit(Studio& studio) {
  PerformStepState& p = studio.perform;
  session::Session& session = studio.session;
  p.fit_error.clear();
  perform::RomDescription rom;
  perform::ActorFitOptions options;
  options.outer_iterations = p.fit_iterations;
  options.max_shift_mm = p.fit_max_shift_mm;
  try {
    if (p.fit_holds[0] != '\0') rom.holds = perform::ParseFrameRanges(p.fit_holds, "holds");
    if (p.fit_neutral[0] != '\0') {
      const auto ranges = perform::ParseFrameRanges(p.fit_neutral, "neutral");
      if (ranges.size() != 1) throw Error("neutral: give one range (A-B)");
      if (const session::Status st = session.UseNeutralFrames(ranges[0]); !st.ok) throw Error(st.message);
      session.FitRbf();  // on the new neutral
    }
  } catch (const std::exception& e) {
    p.fit_error = e.what();
    return;
  }
  session.FitActorRig(rom, options);
}

void DrawActorFitResult(const session::FacePart& face) {
  if (!face.model || face.model != face.actor_fit_model || !face.actor_fit.is_object()) return;
  const nlohmann::json& fit = face.actor_fit;
  const double before = fit.value("initial_rms_mm", 0.0), after = fit.value("final_rms_mm", 0.0);
  const ImVec4 colour = after < before ? kGood : kWarn;
  LabelValue("IK residual", Format("%.3f -> %.3f mm RMS", before, after), 130.f, &colour);
  Tip("The IK's marker residual over the held expressions, with the rig before the fit and with the fitted rig");
  const size_t holds = fit.contains("holds") ? fit["holds"].size() : 0;
  const size_t markers = fit.contains("markers") ? fit["markers"].size() : 0;
  ImGui::TextDisabled("%d muscles fitted to %zu holds, %zu markers", fit.value("muscles_fitted", 0), holds, markers);
  if (holds > 0) {
    std::string list;
    for (const auto& h : fit["holds"]) list += (list.empty() ? "" : ", ") + h.get<std::string>();
    ImGui::PushTextWrapPos(0.f);
    ImGui::TextDisabled("holds: %s", list.c_str());
    ImGui::PopTextWrapPos();
  }
  ImGui::PushTextWrapPos(0.f);
  ImGui::TextDisabled(face.rig_edited ? "Unsaved: the Map step's Save setup keeps the fitted rig and this record"
                                      : "From the setup loaded");
  ImGui::PopTextWrapPos();
}

void DrawActorFit(Studio& studio) {
  PerformStepState& p = studio.perform;
  session::Session& session = studio.session;
  const session::FacePart& face = session.face();
  const session::MappingPart& m = session.mapping();
  const session::JobHandle& job = face.actor_fit_job;
  if (job.valid() && !job.SameJob(p.fit_opened_for)) {  // a fit started (here or by the start-up script)
    ImGui::SetNextItemOpen(true);
    p.fit_opened_for = job;
  }
  if (!ImGui::CollapsingHeader("Actor fit (range of motion)")) return;
  Tip("Fit each muscle's attachment, zone and fall-off to this actor's held expressions, so the IK reproduces "
      "their markers (issue 12). The take: the Map step's, tracked while the actor holds a neutral and a handful "
      "of expressions.");
  const bool take = m.source == MarkerSource::kTake && m.take;
  if (take)
    ImGui::TextDisabled("take: %s, %d frames", fs::path(m.take->source).filename().string().c_str(),
                        m.take->frame_count());
  else
    ImGui::TextDisabled("Load the actor's range-of-motion take in the Map step");
  const bool running = job.running();
  {
    Disabled off(running);
    ImGui::SetNextItemWidth(-1);
    ImGui::InputTextWithHint("##fit_holds", "holds: found, or 40-60,smile:90-110", p.fit_holds, sizeof(p.fit_holds));
    Tip("The held expressions as frame ranges of the take; empty: runs of still frames away from the neutral");
    ImGui::SetNextItemWidth(-1);
    ImGui::InputTextWithHint("##fit_neutral", "neutral: the mapping's, or frames A-B", p.fit_neutral,
                             sizeof(p.fit_neutral));
    Tip("The frames the actor holds the neutral; the RBF is fitted again on it");
    ImGui::SetNextItemWidth(-80);
    ImGui::SliderInt("Iterations", &p.fit_iterations, 1, 20);
    Tip("IK / rig alternations");
    ImGui::SetNextItemWidth(-80);
    ImGui::SliderFloat("Max shift", &p.fit_max_shift_mm, 0.f, 20.f, "%.1f mm");
    Tip("The bound on each attachment point's move on the mesh");
  }
  {
    Disabled off(!take || !face.model || !m.Ready() || running || session.run().running);
    if (ImGui::Button(running ? "Fitting..." : "Fit rig to actor")) StartActorFit(studio);
  }
  if (running) {
    ImGui::SameLine();
    if (ImGui::SmallButton("Cancel")) job.Cancel();
    const char* spinner = "|/-\\";
    ImGui::TextDisabled("%s  %c", job.stage().c_str(), spinner[static_cast<int>(ImGui::GetTime() * 8) % 4]);
  } else if (job.failed()) {
    ImGui::PushTextWrapPos(0.f);
    ImGui::TextColored(kBad, "%s", job.message().c_str());
    ImGui::PopTextWrapPos();
  } else if (job.cancelled()) {
    ImGui::TextDisabled("Cancelled: the rig is as it was");
  }
  if (!p.fit_error.empty()) ImGui::TextColored(kBad, "%s", p.fit_error.c_str());
  DrawActorFitResult(face);
}

void DrawTimeline(Studio& studio) {
  PerformStepState& p = studio.perform;
  Heading("Recording");
  const session::PerformanceRecording* recording = Recording(studio);
  if (!recording) {
    ImGui::TextDisabled("Nothing recorded yet: Run with Record on, or Process the whole take.");
    return;
  }
  const session::PerformanceRecording& rec = *recording;
  const int shown = std::clamp(studio.session.recording().shown_frame, 0, rec.frame_count() - 1);
  {
    Disabled off(studio.session.run().running);
    if (ImGui::Button(p.playing ? "Pause" : "Play", ImVec2(60, 0))) {
      p.playing = !p.playing;
      if (p.playing) {
        const int from = shown >= rec.frame_count() - 1 ? 0 : shown;
        studio.session.ShowRecordedFrame(from);
        p.play_clock_s = rec.frames[from].time_s - rec.frames.front().time_s;
        p.last_tick = session::PerformClock::now();
      }
    }
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1);
    int k = shown;
    char fmt[64];
    std::snprintf(fmt, sizeof(fmt), "frame %%d / %d  %.2f s", rec.frame_count() - 1,
                  rec.frames[std::clamp(k, 0, rec.frame_count() - 1)].time_s);
    if (ImGui::SliderInt("##timeline", &k, 0, rec.frame_count() - 1, fmt)) {
      p.playing = false;
      studio.session.ShowRecordedFrame(k);
    }
  }
  ImGui::SetNextItemWidth(90);
  ImGui::SliderFloat("Speed", &p.speed, 0.1f, 2.f, "%.1fx");
  ImGui::SameLine();
  ImGui::Checkbox("Loop", &p.loop);
  ImGui::SameLine();
  ImGui::TextDisabled("%.1f s, IK %.2f mm", rec.duration_s(), rec.frames[shown].ik_rms_mm);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("%d frames; RMS marker residual after IK at this frame", rec.frame_count());
}

void DrawExpression(Studio& studio) {
  const session::RecordedFrame* r = ShownFrame(studio);
  face::ExpressionEstimate e;
  if (const session::PerformOutput* live = Live(studio); live && live->frame.expression)
    e = *live->frame.expression;
  else if (r)
    e = r->expression;
  else
    return;
  Heading("Expression");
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
  const session::PerformanceRecording* recording = Recording(studio);
  if (!recording) return;
  const session::PerformanceRecording& rec = *recording;
  const int shown = std::clamp(studio.session.recording().shown_frame, 0, rec.frame_count() - 1);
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
  Heading("Contraction curves");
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
    const float now = values[shown];
    char overlay[96];
    std::snprintf(overlay, sizeof(overlay), jaw ? "%s  %.1f deg" : "%s  %.2f", rec.dof_names[d].c_str(), now);
    const float lo = jaw ? -2.f : 0.f;
    const float hi = jaw ? std::max(5.f, *std::max_element(values.begin(), values.end())) : 1.f;
    PlotWithCursor(("##c" + std::to_string(d)).c_str(), values, overlay, lo, hi, 40.f,
                   rec.frame_count() > 1 ? static_cast<float>(shown) / (rec.frame_count() - 1) : 0.f);
  }
}

void DrawResiduals(Studio& studio) {
  const session::RecordedFrame* r = ShownFrame(studio);
  const auto& names = studio.session.mapping().names;
  std::vector<double> residual;
  if (const session::PerformOutput* live = Live(studio))
    residual = live->frame.residual_mm;
  else if (r)
    residual = r->residual_mm;
  if (residual.empty()) return;
  if (!ImGui::CollapsingHeader("IK residual per marker", ImGuiTreeNodeFlags_DefaultOpen)) return;
  for (size_t i = 0; i < residual.size() && i < names.size(); ++i) {
    char text[64];
    if (std::isfinite(residual[i]))
      std::snprintf(text, sizeof(text), "%.3f mm", residual[i]);
    else
      std::snprintf(text, sizeof(text), "not tracked");
    ImGui::SetNextItemWidth(120);
    ImGui::TextUnformatted(names[i].c_str());
    ImGui::SameLine(120);
    ImGui::ProgressBar(std::isfinite(residual[i]) ? std::min(1.f, static_cast<float>(residual[i]) / 1.f) : 0.f,
                       ImVec2(-1, 0), text);
  }
  ImGui::TextDisabled("bars full at 1 mm");
}

}  // namespace

void TickPerformStep(Studio& studio) {
  PerformStepState& p = studio.perform;
  const session::PerformanceRecording* rec = Recording(studio);
  if (studio.session.run().running || !p.playing || !rec) return;
  // Playing the recording back at its recorded times.
  const auto now = session::PerformClock::now();
  p.play_clock_s += std::chrono::duration<double>(now - p.last_tick).count() * p.speed;
  p.last_tick = now;
  const double t = rec->frames.front().time_s + p.play_clock_s;
  int k = static_cast<int>(std::upper_bound(rec->frames.begin(), rec->frames.end(), t,
                                            [](double v, const session::RecordedFrame& f) { return v < f.time_s; }) -
                           rec->frames.begin()) -
          1;
  if (k >= rec->frame_count() - 1) {
    k = rec->frame_count() - 1;
    if (p.loop)
      p.play_clock_s = 0;
    else
      p.playing = false;
  }
  studio.session.ShowRecordedFrame(std::max(0, k));
}

void DrawPerformStep(Studio& studio) {
  PerformStepState& p = studio.perform;
  session::Session& session = studio.session;
  const session::MappingPart& m = session.mapping();
  const bool running = session.run().running;
  Title("Source");
  if (m.source == MarkerSource::kLive) {
    ImGui::Text("Track step, live (%zu markers)", session.markers().names.size());
  } else if (m.take) {
    ImGui::Text("%s, %d frames at %.0f Hz",
                m.take->source == "synthetic" ? "synthetic take" : fs::path(m.take->source).filename().string().c_str(),
                m.take->frame_count(), m.take->rate_hz);
  } else {
    ImGui::TextDisabled("No markers: load a take or go live in the Map step");
  }
  const bool ready = session.face().model && m.Ready();
  if (!ready)
    ImGui::TextColored(
        kWarn, "%s",
        !session.face().model ? "the face has no muscle rig yet" : "map the markers first (pairs and a fitted RBF)");

  Heading("Solver");
  {
    Disabled off(running);
    perform::IkSolverKind solver = session.ik().solver;
    ImGui::SetNextItemWidth(-1);
    if (EnumCombo("##solver", &solver, kSolvers)) session.SetIkSolver(solver);
    Tip("DLS: all muscles and the jaw at once (bounded Levenberg-Marquardt), warm-started.\n"
        "JT: the paper's Algorithm 2 as written, the baseline; many more iterations.");
    perform::DeformMode mode = session.ik().mode;
    if (EnumRadios(&mode, kModes)) session.SetDeformMode(mode);
    Tip("The solved contractions drive the layered skin simulation");
  }

  Heading("Perform");
  {
    Disabled off(!ready);
    if (!running) {
      if (ImGui::Button("Run", ImVec2(90, 0))) {
        p.playing = false;
        session::RunOptions options;
        options.record = p.record;
        options.loop = p.loop;
        options.speed = p.speed;
        session.StartRun(options);
      }
      Tip("Stream the markers through map -> IK -> deform on a worker, at the source's rate");
    } else if (ImGui::Button("Stop", ImVec2(90, 0))) {
      session.StopRun();
    }
    ImGui::SameLine();
    ImGui::Checkbox("Record", &p.record);
    ImGui::SameLine();
    const bool processing = p.process_job.running();
    Disabled cannot(!(m.source == MarkerSource::kTake && m.take && !processing && !running));
    if (ImGui::Button(processing ? "Processing..." : "Process take")) p.process_job = session.ProcessTake();
    Tip("Perform every frame of the take as fast as possible into a new recording");
  }
  DrawStats(studio);
  DrawActorFit(studio);
  DrawStream(studio);
  if (running && (session.run().options.loop != p.loop || session.run().options.speed != p.speed)) {
    session::RunOptions options = session.run().options;
    options.loop = p.loop;
    options.speed = p.speed;
    session.SetRunOptions(options);
  }

  DrawTimeline(studio);
  DrawExpression(studio);
  DrawCurves(studio);
  DrawResiduals(studio);
  studio.viewport_hooks.overlay = [&studio](OverlayRenderer& overlay) { DrawTargetsOverlay(studio, overlay); };
}

}  // namespace facecap::app
