#include "app/studio/capture_step.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>

#include "app/studio/studio_state.h"
#include "app/studio/widgets.h"
#include "facecap/capture/playback_source.h"
#include "facecap/core/error.h"
#include "facecap/session/source_request.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;
using namespace widgets;

ImVec4 StateColour(SessionState state) {
  switch (state) {
    case SessionState::kRunning: return kGood;
    case SessionState::kOpening: return kWarn;
    case SessionState::kError: return kBad;
    default: return kMuted;
  }
}

std::string DefaultTakeDir() {
  const std::time_t now = std::time(nullptr);
  char name[64];
  std::strftime(name, sizeof(name), "take_%Y%m%d_%H%M%S", std::localtime(&now));
  return (fs::current_path() / "takes" / name).string();
}

// Restarts the worker around a change to the finite source (the worker must not be running while
// its source is touched). Keeps the paused state.
template <typename Fn>
void WithSourceStopped(Studio& studio, Fn&& fn) {
  CaptureStepState& s = studio.capture;
  if (!studio.session.capture() || !studio.session.source().playback) return;
  studio.session.capture()->Stop();
  fn(*studio.session.source().playback);
  if (!s.paused) studio.session.capture()->Start();
}

void DrawSourceChooser(Studio& studio) {
  CaptureStepState& s = studio.capture;
  SourceRequest& r = s.request;
  const char* kinds[] = {"Synthetic subject", "Synthetic calibration target", "Cameras (UVC / Firewire)",
                         "Recorded take", "Video or image files"};
  int choice = static_cast<int>(r.choice);
  ImGui::SetNextItemWidth(-1);
  if (ImGui::Combo("##kind", &choice, kinds, 5)) r.choice = static_cast<SourceChoice>(choice);

  switch (r.choice) {
    case SourceChoice::kSyntheticSubject:
      ImGui::SetNextItemWidth(110);
      ImGui::InputInt("Seed", &r.seed);
      Help("Noise, skin texture and the muscle performance follow the seed: same seed, same images.");
      ImGui::SetNextItemWidth(110);
      ImGui::InputInt("Frames", &r.frames, 30, 300);
      r.frames = std::max(1, r.frames);
      Help("Length of the performance before it loops (15 frames per second).");
      ImGui::SetNextItemWidth(110);
      ImGui::SliderFloat("Noise (grey)", &r.noise_sigma, 0.f, 10.f, "%.1f");
      ImGui::Checkbox("Hand occluder", &r.occluder);
      Help("A hand passes in front of the face from 1/4 to 1/2 of the frames: markers are hidden.");
      ImGui::SameLine();
      ImGui::Checkbox("Muscles", &r.muscles);
      Help("On: the default face performs a known muscle performance. Off: rigid head motion only.");
      break;
    case SourceChoice::kSyntheticTarget: {
      const char* targets[] = {"circles30", "chessboard:9x6:25", "acircles:4x11:20"};
      int t = r.target_spec == "circles30" ? 0 : r.target_spec.rfind("chessboard", 0) == 0 ? 1 : 2;
      ImGui::SetNextItemWidth(170);
      if (ImGui::Combo("Target", &t, targets, 3)) r.target_spec = targets[t];
      Help(
          "A printed target moving through random known poses in front of the virtual rig: it holds "
          "each pose still for about a second, then glides to the next. Use it to try the Calibrate wizard.");
      ImGui::SetNextItemWidth(110);
      ImGui::InputInt("Seed", &r.seed);
      ImGui::SetNextItemWidth(110);
      ImGui::SliderFloat("Noise (grey)", &r.noise_sigma, 0.f, 10.f, "%.1f");
      break;
    }
    case SourceChoice::kDevices: {
      if (!s.devices_listed) {
        s.devices = ListCaptureDevices();
        s.devices_listed = true;
      }
      if (s.devices.empty()) {
        ImGui::TextColored(kWarn, "No camera pairs found.");
        ImGui::TextDisabled("Two UVC webcams (/dev/video*) or two IIDC\nFirewire cameras are needed.");
      } else {
        s.device_index = std::clamp(s.device_index, 0, static_cast<int>(s.devices.size()) - 1);
        ImGui::SetNextItemWidth(-1);
        if (ImGui::BeginCombo("##device", s.devices[s.device_index].label.c_str())) {
          for (int i = 0; i < static_cast<int>(s.devices.size()); ++i)
            if (ImGui::Selectable(s.devices[i].label.c_str(), i == s.device_index)) s.device_index = i;
          ImGui::EndCombo();
        }
        r.device_spec = s.devices[s.device_index].spec;
      }
      if (ImGui::Button("Refresh")) s.devices_listed = false;
      ImGui::SameLine();
      ImGui::TextDisabled("or spec:");
      ImGui::SameLine();
      ImGui::SetNextItemWidth(-1);
      ImGui::InputTextWithHint("##spec", "uvc:0,2", &r.device_spec);
      ImGui::TextColored(kMuted, "Camera controls");
      const char* sizes[] = {"640 x 480", "800 x 600", "1280 x 720"};
      const int widths[] = {640, 800, 1280}, heights[] = {480, 600, 720};
      int size = r.width_px == 800 ? 1 : r.width_px == 1280 ? 2 : 0;
      ImGui::SetNextItemWidth(120);
      if (ImGui::Combo("Resolution", &size, sizes, 3)) {
        r.width_px = widths[size];
        r.height_px = heights[size];
      }
      const char* rates[] = {"15 fps", "30 fps"};
      int rate = r.rate_hz == 15 ? 0 : 1;
      ImGui::SetNextItemWidth(120);
      if (ImGui::Combo("Rate", &rate, rates, 2)) r.rate_hz = rate == 0 ? 15 : 30;
      ImGui::TextDisabled(
          "Exposure, focus and white balance are locked\n(manual) at open; refusals show in the status.");
      break;
    }
    case SourceChoice::kTake: {
      ImGui::SetNextItemWidth(-1);
      ImGui::InputTextWithHint("##take", "take folder (holds take.json)", &r.take_dir);
      const std::string& last_take = studio.session.source().last_take_dir;
      if (!last_take.empty() && ImGui::SmallButton("Use the last recorded take")) r.take_dir = last_take;
      break;
    }
    case SourceChoice::kFiles:
      ImGui::SetNextItemWidth(-1);
      ImGui::InputTextWithHint("##left", "left: video, or left/%04d.png", &r.left_path);
      ImGui::SetNextItemWidth(-1);
      ImGui::InputTextWithHint("##right", "right: video, or right/%04d.png", &r.right_path);
      break;
  }
  if (r.choice == SourceChoice::kTake || r.choice == SourceChoice::kFiles) {
    ImGui::Checkbox("Loop", &r.loop);
    ImGui::SameLine();
    ImGui::Checkbox("Recorded rate", &r.recorded_rate);
    Help("On: play at the rate the take was recorded. Off: as fast as frames can be read.");
  }

  ImGui::Spacing();
  ImGui::BeginDisabled(s.open_job.running());
  if (ImGui::Button(studio.session.capture() ? "Reopen" : "Open source", ImVec2(120, 0))) SubmitOpenSource(studio, r);
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!studio.session.capture());
  if (ImGui::Button("Close", ImVec2(80, 0))) CloseSource(studio);
  ImGui::EndDisabled();
}

void DrawStatus(Studio& studio) {
  CaptureStepState& s = studio.capture;
  const SessionStats& st = s.stats;
  if (s.open_job.running()) {
    StatusDot(kWarn, "opening...");
    return;
  }
  if (!studio.session.capture()) {
    StatusDot(kMuted, "no source open");
    return;
  }
  std::string state = SessionStateName(st.state);
  if (s.paused && st.state != SessionState::kRunning) state = "paused";
  StatusDot(s.paused ? kWarn : StateColour(st.state), state + "  " + studio.session.source().label);
  if (!st.message.empty()) {
    ImGui::PushTextWrapPos(0.f);
    ImGui::TextColored(st.state == SessionState::kError ? kBad : kMuted, "%s", st.message.c_str());
    ImGui::PopTextWrapPos();
  }
  if (st.info.width_px > 0) {
    LabelValue("Images", Format("%.0f x %.0f px", st.info.width_px, st.info.height_px) +
                             (st.info.rate_hz > 0 ? Format(" @ %.0f Hz", st.info.rate_hz) : ""));
  }
  const ImVec4 fps_colour = st.info.rate_hz > 0 && st.fps < 0.8 * st.info.rate_hz && st.state == SessionState::kRunning
                                ? kWarn
                                : ImVec4(1, 1, 1, 1);
  LabelValue("Rate", Format("%.1f fps", st.fps), 130.f, &fps_colour);
  if (!s.fps_history.empty()) {
    std::vector<float> h(s.fps_history.begin(), s.fps_history.end());
    ImGui::SameLine(220);
    ImGui::PlotLines("##fps", h.data(), static_cast<int>(h.size()), 0, nullptr, 0.f,
                     std::max(1.f, static_cast<float>(st.info.rate_hz) * 1.2f), ImVec2(-1, 16));
  }
  LabelValue("Frames", std::to_string(st.frames));
  const ImVec4 drop_colour = st.source_dropped > 0 ? kWarn : ImVec4(1, 1, 1, 1);
  LabelValue("Dropped", std::to_string(st.source_dropped), 130.f, &drop_colour);
  Tip("Frames the source could not pair (left/right more than half a frame apart) or lost.");
  LabelValue("Skew", Format("%+.2f ms  (max %.2f)", st.skew_ms, st.max_abs_skew_ms));
  Tip("Right minus left capture timestamp of the latest pair, and the largest |skew| since start.");
}

void DrawPlayback(Studio& studio) {
  CaptureStepState& s = studio.capture;
  if (!studio.session.capture() || !studio.session.source().playback) return;
  Heading("Playback");
  const int64_t count = s.stats.info.frame_count;
  const bool recording = s.stats.recording;
  const bool running = s.stats.state == SessionState::kRunning && !s.paused;
  ImGui::BeginDisabled(recording);
  if (ImGui::Button(running ? "Pause" : "Play", ImVec2(70, 0))) {
    if (running) {
      studio.session.capture()->Stop();
      s.paused = true;
    } else {
      s.paused = false;
      if (s.stats.state == SessionState::kEnded) {
        studio.session.capture()->Stop();
        studio.session.source().playback->Seek(0);
      }
      studio.session.capture()->Start();
    }
  }
  if (recording) Tip("Stop recording to pause or seek.");
  ImGui::SameLine();
  if (ImGui::Button("|<")) {
    WithSourceStopped(studio, [&](PlaybackSource& p) { p.Seek(0); });
    if (s.paused) {
      s.stop_at_frame = 0;
      studio.session.capture()->Start();
    }
  }
  Tip("Back to the first frame");
  ImGui::SameLine();
  PlaybackOptions options = studio.session.source().playback->options();
  bool loop = options.loop, recorded = options.rate == PlaybackRate::kRecorded;
  if (ImGui::Checkbox("Loop##pb", &loop)) {
    options.loop = loop;
    WithSourceStopped(studio, [&](PlaybackSource& p) { p.set_options(options); });
  }
  ImGui::SameLine();
  if (ImGui::Checkbox("Real time", &recorded)) {
    options.rate = recorded ? PlaybackRate::kRecorded : PlaybackRate::kAsFastAsPossible;
    WithSourceStopped(studio, [&](PlaybackSource& p) { p.set_options(options); });
  }
  Tip("Play at the recorded rate; off: as fast as frames can be produced.");
  if (count > 0) {
    if (!ImGui::IsAnyItemActive() || s.stop_at_frame >= 0) s.seek_frame = static_cast<int>(studio.preview.frame.index);
    ImGui::SetNextItemWidth(-1);
    const double rate = s.stats.info.rate_hz > 0 ? s.stats.info.rate_hz : 30;
    char format[64];
    std::snprintf(format, sizeof(format), "frame %%d / %lld  (%s)", static_cast<long long>(count - 1),
                  Duration(s.seek_frame / rate).c_str());
    ImGui::SliderInt("##seek", &s.seek_frame, 0, static_cast<int>(count - 1), format);
    if (ImGui::IsItemDeactivatedAfterEdit()) {
      const int target = s.seek_frame;
      studio.session.capture()->Stop();
      studio.session.source().playback->Seek(target);
      if (s.paused) s.stop_at_frame = target;
      studio.session.capture()->Start();
    }
  }
  ImGui::EndDisabled();
}

void DrawRecording(Studio& studio) {
  CaptureStepState& s = studio.capture;
  Heading("Record");
  const SessionStats& st = s.stats;
  if (s.record_dir.empty()) s.record_dir = DefaultTakeDir();
  ImGui::BeginDisabled(st.recording);
  ImGui::SetNextItemWidth(-1);
  ImGui::InputText("##recdir", &s.record_dir);
  ImGui::EndDisabled();
  Tip("The take folder: take.json, timestamps.csv, left/ and right/ PNG frames (and truth/ for synthetic sources).");
  const bool can_record = studio.session.capture() && st.state == SessionState::kRunning;
  if (!st.recording) {
    ImGui::BeginDisabled(!can_record);
    ImGui::PushStyleColor(ImGuiCol_Button, ImVec4(0.55f, 0.16f, 0.16f, 1.f));
    ImGui::PushStyleColor(ImGuiCol_ButtonHovered, ImVec4(0.72f, 0.22f, 0.2f, 1.f));
    if (ImGui::Button("Record", ImVec2(120, 0))) studio.session.StartRecording(TakeWriterOptions{s.record_dir});
    ImGui::PopStyleColor(2);
    ImGui::EndDisabled();
    if (!can_record) {
      ImGui::SameLine();
      ImGui::TextDisabled("open a running source first");
    }
  } else {
    if (ImGui::Button("Stop recording", ImVec2(120, 0))) {
      studio.session.StopRecording();
      s.record_dir = DefaultTakeDir();
    }
    ImGui::SameLine();
    const float t = static_cast<float>(ImGui::GetTime());
    StatusDot(std::fmod(t, 1.f) < 0.6f ? kBad : ImVec4(0.4f, 0.15f, 0.15f, 1.f),
              "REC " + Duration(st.recording_seconds));
  }
  const session::SourcePart& source = studio.session.source();
  const TakeWriterStats& w = st.recording ? st.writer : source.last_take;
  if (st.recording || !source.last_take_dir.empty()) {
    LabelValue("Written", std::to_string(w.frames_written) + " frames, " + Bytes(w.bytes_written));
    const ImVec4 c = w.frames_dropped > 0 ? kWarn : ImVec4(1, 1, 1, 1);
    LabelValue(
        "Dropped",
        std::to_string(w.frames_dropped) + (st.recording ? "  (queue " + std::to_string(w.queue_depth) + ")" : ""),
        130.f, &c);
    Tip("Frames refused because the writer's queue was full (the disk is slower than the camera).");
    if (w.failed) {
      ImGui::PushTextWrapPos(0.f);
      ImGui::TextColored(kBad, "%s", w.error.c_str());
      ImGui::PopTextWrapPos();
    }
    if (!st.recording && !source.last_take_dir.empty()) {
      ImGui::TextDisabled("Last take: %s", source.last_take_dir.c_str());
      if (ImGui::SmallButton("Play it back")) {
        SourceRequest r = s.request;
        r.choice = SourceChoice::kTake;
        r.take_dir = source.last_take_dir;
        s.request = r;
        SubmitOpenSource(studio, r);
      }
    }
  }
}

}  // namespace

void SubmitOpenSource(Studio& studio, const SourceRequest& request) {
  studio.capture.open_job = studio.session.OpenSource(request);
}

void CloseSource(Studio& studio) { studio.session.CloseSource(); }

void DrawCaptureStep(Studio& studio) {
  ImGui::TextColored(kHeading, "Source");
  DrawSourceChooser(studio);
  Heading("Status");
  DrawStatus(studio);
  DrawPlayback(studio);
  DrawRecording(studio);
}

void TickCaptureStep(Studio& studio) {
  CaptureStepState& s = studio.capture;
  // A take finished (also by the session, when another source opened): the next one goes elsewhere.
  if (!s.record_dir.empty() && s.record_dir == studio.session.source().last_take_dir) s.record_dir.clear();
  if (s.source_revision != studio.session.source().revision) {  // another source (or none)
    s.source_revision = studio.session.source().revision;
    s.paused = false;
    s.stats = {};
    s.fps_history.clear();
    s.stop_at_frame = -1;
  }
  if (!studio.session.capture()) return;
  s.stats = studio.session.capture()->Stats();
  if (s.stop_at_frame >= 0 && studio.preview.frame_is_new && studio.preview.frame.index >= s.stop_at_frame) {
    studio.session.capture()->Stop();
    s.stop_at_frame = -1;
  }
  static double last_sample = 0;
  const double now = ImGui::GetTime();
  if (now - last_sample > 0.25) {
    last_sample = now;
    s.fps_history.push_back(static_cast<float>(s.stats.fps));
    while (s.fps_history.size() > 60) s.fps_history.pop_front();
  }
}

}  // namespace facecap::app
