// The Track step's panel and per-frame work: the tracker thread is fed the live frames; the panel
// edits the colour predicate, the template, the neutral, the filter, and shows per-marker figures.
#include "app/studio/track_step.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <cmath>
#include <filesystem>

#include "app/studio/studio_state.h"
#include "app/studio/track_ui.h"
#include "app/studio/widgets.h"
#include "facecap/core/error.h"
#include "facecap/session/track_worker.h"
#include "facecap/tracking/colour_presets.h"

namespace facecap::app {
namespace {

using namespace widgets;
constexpr EnumChoice<StickerColour> kPresets[] = {{StickerColour::kBlue, "blue"},
                                                  {StickerColour::kGreen, "green"},
                                                  {StickerColour::kRed, "red"},
                                                  {StickerColour::kYellow, "yellow"}};
constexpr EnumChoice<StickerColour> kPresetsAndTrained[] = {{StickerColour::kBlue, "blue"},
                                                            {StickerColour::kGreen, "green"},
                                                            {StickerColour::kRed, "red"},
                                                            {StickerColour::kYellow, "yellow"},
                                                            {StickerColour::kTrained, "trained"}};
constexpr EnumChoice<PlotQuantity> kQuantities[] = {{PlotQuantity::kHead, "head frame"},
                                                    {PlotQuantity::kDivergence, "divergence"},
                                                    {PlotQuantity::kCamera, "camera frame"}};

constexpr EnumChoice<TrackMaskMode> kMaskModes[] = {
    {TrackMaskMode::kOff, "off"}, {TrackMaskMode::kOverlay, "overlay"}, {TrackMaskMode::kMaskOnly, "mask only"}};
constexpr EnumChoice<TrackViewportFrame> kViewportFrames[] = {
    {TrackViewportFrame::kHead, "head frame (expression only)"},
    {TrackViewportFrame::kCamera, "camera frame (with head motion)"}};

const char* PresetName(StickerColour colour) {
  for (const auto& c : kPresets)
    if (c.value == colour) return c.label;
  return "blue";
}

// The session dropped or rebuilt its tracker (a new source, layout or options): the view's history
// and clicks belong to the old one.
void FollowTracker(Studio& studio) {
  TrackStepState& t = studio.track;
  const session::TrackingPart& tracking = studio.session.tracking();
  if (t.worker_revision == tracking.worker_revision) return;
  t.worker_revision = tracking.worker_revision;
  t.history.assign(tracking.worker ? tracking.layout.size() : 0, {});
  t.history_serial = -1;
  t.uploaded_serial = -1;
  t.labelling = false;
  t.label_left.clear();
  t.label_right.clear();
  t.camera_from_head_ref.reset();
  if (t.selected >= tracking.layout.size()) t.selected = 0;
}

void AppendHistory(Studio& studio) {
  TrackStepState& t = studio.track;
  const TrackSnapshot& s = *t.snapshot;
  if (!s.has_frame || s.serial == t.history_serial) return;
  t.history_serial = s.serial;
  if (s.frozen) return;
  if (t.history.size() != s.result.markers.size()) t.history.assign(s.result.markers.size(), {});
  for (size_t i = 0; i < s.result.markers.size(); ++i) {
    const TrackedMarker& m = s.result.markers[i];
    auto& h = t.history[i];
    if (!h.empty() && h.back().time_s >= s.result.time_s) continue;  // the same frame republished
    h.push_back({s.result.time_s, m.status, m.point_in_left_mm, m.point_in_head_mm, m.divergence_mm});
    while (static_cast<int>(h.size()) > t.history_length) h.pop_front();
  }
  // The camera-frame view of the viewport is anchored on the head pose when the neutral is ready.
  if (!s.neutral_ready)
    t.camera_from_head_ref.reset();
  else if (!t.camera_from_head_ref && s.result.camera_from_head)
    t.camera_from_head_ref = s.result.camera_from_head;
}

void SubmitTrain(Studio& studio) {
  const TrackStepState& t = studio.track;
  studio.session.TrainColour(t.positive_samples, t.negative_samples);
}

void ChoosePreset(Studio& studio, StickerColour choice) {
  TrackStepState& t = studio.track;
  const session::Status status = choice == StickerColour::kTrained ? studio.session.UseTrainedColour()
                                                                   : studio.session.UseColourPreset(PresetName(choice));
  if (!status.ok) return;
  t.colour = choice;
  if (t.positive_samples.empty() || t.negative_samples.empty()) return;
  try {
    t.separability = studio.session.ColourInUse().Evaluate(t.positive_samples, t.negative_samples);
  } catch (const std::exception& e) {
    studio.log.Error(e.what());
  }
}

// The session's predicate changed (chosen or trained): the panel shows it (the session's tracker
// takes it itself).
void FollowColour(Studio& studio) {
  TrackStepState& t = studio.track;
  const session::ColourPart& colour = studio.session.colour();
  if (t.colour_revision == colour.revision) return;
  t.colour_revision = colour.revision;
  if (colour.predicate && colour.trained && colour.predicate->name() == "trained") {
    t.colour = StickerColour::kTrained;
    t.separability = colour.trained_separability;
  }
}

void DrawStatus(Studio& studio) {
  TrackStepState& t = studio.track;
  const session::TrackingPart& tracking = studio.session.tracking();
  if (!studio.session.capture()) {
    ImGui::TextColored(kWarn, "No source.");
    ImGui::TextWrapped("Open cameras or a take in the Capture step (or start the studio with --source synth).");
    return;
  }
  bool enabled = tracking.enabled;
  if (ImGui::Checkbox("Track live frames", &enabled)) studio.session.SetTrackingEnabled(enabled);
  Tip("Runs the tracker on every new frame on a worker thread. Frames that arrive while it is busy are skipped.");
  if (!tracking.worker) {
    if (!tracking.error.empty()) {
      ImGui::PushStyleColor(ImGuiCol_Text, kBad);
      ImGui::TextWrapped("%s", tracking.error.c_str());
      ImGui::PopStyleColor();
      if (ImGui::Button("Retry")) studio.session.RetryTracking();
    } else {
      ImGui::TextDisabled("Waiting for the first frame...");
    }
    return;
  }
  ImGui::TextColored(tracking.rig_is_fallback ? kWarn : kMuted, "Rig: %s", tracking.rig_description.c_str());
  if (tracking.rig_is_fallback)
    Tip("No calibrated rig for this source yet. 2D tracking works; 3D positions, epipolar checks "
        "and the head frame are only as good as this stand-in rig.");
  if (!t.snapshot || !t.snapshot->has_frame) {
    ImGui::TextDisabled("Waiting for the first tracked frame...");
    return;
  }
  const TrackSnapshot& s = *t.snapshot;
  int tracked = 0, carried = 0, lost = 0;
  for (const TrackedMarker& m : s.result.markers)
    (m.status == MarkerStatus::kTracked ? tracked : m.status == MarkerStatus::kCarried ? carried : lost)++;
  ImGui::TextColored(kGood, "%d tracked", tracked);
  ImGui::SameLine();
  ImGui::TextColored(carried ? kCarriedText : kMuted, "%d carried", carried);
  ImGui::SameLine();
  ImGui::TextColored(lost ? kBad : kMuted, "%d lost", lost);
  ImGui::TextDisabled("%.1f ms/frame, %lld frames, %lld skipped", s.process_ms, static_cast<long long>(s.processed),
                      static_cast<long long>(s.dropped));
  Tip("Tracking time of the last frame on the worker thread, and frames skipped because it was busy (or frozen).");
}

void DrawColourSection(Studio& studio) {
  TrackStepState& t = studio.track;
  if (!ImGui::CollapsingHeader("Colour predicate", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ImGui::SetNextItemWidth(120);
  StickerColour choice = t.colour;
  if (studio.session.colour().trained ? EnumCombo("Sticker colour", &choice, kPresetsAndTrained)
                                      : EnumCombo("Sticker colour", &choice, kPresets))
    ChoosePreset(studio, choice);
  Tip("A preset trained on synthetic stickers and skin, or your own predicate trained from samples you brush on the "
      "images.");

  bool brushing = t.tool == TrackTool::kBrush;
  if (ImGui::Checkbox("Brush samples", &brushing)) t.tool = brushing ? TrackTool::kBrush : TrackTool::kSelect;
  Tip("On the camera images: left-drag paints marker (positive) samples, right-drag paints background (negative) "
      "samples: skin, lips, hair, eyes, the backdrop.");
  ImGui::SameLine();
  ImGui::BeginDisabled(!brushing);
  if (ImGui::RadioButton("marker", !t.brush_negative)) t.brush_negative = false;
  ImGui::SameLine();
  if (ImGui::RadioButton("background", t.brush_negative)) t.brush_negative = true;
  Tip("What the left button paints (the right button always paints background).");
  ImGui::SetNextItemWidth(150);
  ImGui::SliderFloat("Brush radius (px)", &t.brush_radius_px, 1.f, 20.f, "%.0f");
  ImGui::EndDisabled();
  ImGui::Checkbox("Freeze frame", &t.freeze);
  Tip("Holds the current frame (tracking pauses) so you can brush on a still image.");
  ImGui::Text("Samples: %zu marker, %zu background", t.positive_samples.size(), t.negative_samples.size());
  ImGui::SameLine();
  if (ImGui::SmallButton("Clear")) {
    t.positive_samples.clear();
    t.negative_samples.clear();
    t.dabs.clear();
    t.separability.reset();
  }
  ImGui::BeginDisabled(t.positive_samples.empty() || t.negative_samples.empty());
  if (ImGui::Button("Train from samples")) SubmitTrain(studio);
  ImGui::EndDisabled();
  Tip("Builds the colour lookup table (Kjeldsen & Kender) from the brushed samples and reports how well they "
      "separate.");
  if (t.separability) {
    const ColourSeparability& s = *t.separability;
    const bool good = s.recall > 0.95 && s.false_positive_rate < 0.01;
    const bool fair = s.recall > 0.85 && s.false_positive_rate < 0.05;
    ImGui::TextColored(good   ? kGood
                       : fair ? kWarn
                              : kBad,
                       "%s",
                       good   ? "Well separated"
                       : fair ? "Fair separation"
                              : "Poor separation: brush more samples");
    ImGui::Text("recall %.1f %%   false pos. %.2f %%", 100 * s.recall, 100 * s.false_positive_rate);
    ImGui::Text("precision %.1f %%   overlap %.3f", 100 * s.precision, s.bhattacharyya);
    Tip("recall: marker samples accepted; false pos.: background samples accepted; overlap: Bhattacharyya "
        "coefficient of the two colour histograms (0 = disjoint, 1 = identical).");
  }
  ImGui::SetNextItemWidth(120);
  EnumCombo("Show mask", &t.mask, kMaskModes);
  Tip("The predicate's accepted pixels in magenta (brighter = higher score), over the image or on a darkened image.");
  if (const auto& trained = studio.session.colour().trained) {
    ImGui::SetNextItemWidth(-70);
    ImGui::InputTextWithHint("##predsave", "predicate.json", &t.predicate_save_path);
    ImGui::SameLine();
    ImGui::BeginDisabled(t.predicate_save_path.empty());
    if (ImGui::Button("Save")) {
      try {
        trained->Save(t.predicate_save_path);
        studio.log.Info("colour predicate saved to " + t.predicate_save_path);
      } catch (const std::exception& e) {
        studio.log.Error(e.what());
      }
    }
    ImGui::EndDisabled();
    Tip("Saves the trained predicate (JSON); facecap track --colour FILE reads it.");
  }
}

void DrawTemplateSection(Studio& studio) {
  TrackStepState& t = studio.track;
  const session::TrackingPart& tracking = studio.session.tracking();
  const MarkerLayout& layout = tracking.layout;
  if (!ImGui::CollapsingHeader("Marker template", ImGuiTreeNodeFlags_DefaultOpen)) return;
  const int n = layout.size();
  ImGui::Text("Layout %s: %d markers, %zu anchors", layout.name.c_str(), n, layout.AnchorIndices().size());
  const TrackSnapshot* s = t.snapshot.get();
  if (!tracking.worker) {
    ImGui::TextDisabled("(starts with the source)");
    return;
  }
  if (t.labelling) {
    const int done_left = static_cast<int>(t.label_left.size()), done_right = static_cast<int>(t.label_right.size());
    const bool left_done = done_left >= n, right_done = !t.label_right_too || done_right >= n;
    ImGui::PushStyleColor(ImGuiCol_ChildBg, ImVec4(0.16f, 0.20f, 0.28f, 1.f));
    ImGui::BeginChild("labelbox", ImVec2(0, ImGui::GetTextLineHeightWithSpacing() * 3.6f), true);
    if (!left_done)
      ImGui::TextColored(kHeading, "Click '%s' in the LEFT view  (%d/%d)", layout.markers[done_left].name.c_str(),
                         done_left + 1, n);
    else if (!right_done)
      ImGui::TextColored(kHeading, "Click '%s' in the RIGHT view  (%d/%d)", layout.markers[done_right].name.c_str(),
                         done_right + 1, n);
    else
      ImGui::TextColored(kGood, "All markers clicked: apply the labels.");
    ImGui::TextDisabled("The frame is frozen. Right-click undoes the last click.");
    ImGui::EndChild();
    ImGui::PopStyleColor();
    if (ImGui::Checkbox("Click the right view too", &t.label_right_too) && !t.label_right_too) t.label_right.clear();
    Tip("Off: the right view's markers are found along each left marker's epipolar line.");
    ImGui::BeginDisabled(!left_done || !right_done);
    if (ImGui::Button("Apply labels")) {
      studio.session.LabelFromClicks(t.label_left, t.label_right_too ? t.label_right : std::vector<Eigen::Vector2d>{});
      t.labelling = false;
    }
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(t.label_left.empty() && t.label_right.empty());
    if (ImGui::Button("Undo")) {
      if (!t.label_right.empty())
        t.label_right.pop_back();
      else
        t.label_left.pop_back();
    }
    ImGui::EndDisabled();
    ImGui::SameLine();
    if (ImGui::Button("Cancel")) t.labelling = false;
    return;
  }
  if (s && s->initialised) {
    ImGui::TextColored(kGood, "Initialised");
    ImGui::SameLine();
    ImGui::TextDisabled("searching %s", "near each marker");
  } else {
    ImGui::TextColored(kWarn, "Not initialised");
    ImGui::SameLine();
    ImGui::TextDisabled("(%zu | %zu candidates)", s ? s->result.left_candidates.size() : 0,
                        s ? s->result.right_candidates.size() : 0);
    ImGui::TextWrapped("Waits until all %d markers are seen in both views, then labels them by fitting the layout.", n);
  }
  if (ImGui::Button("Auto-initialise")) {
    studio.session.ResetTrackingTemplate();
  }
  Tip("Forgets the template; the next frame with every marker visible in both views is labelled by fitting the layout "
      "(Umeyama similarity + Hungarian assignment).");
  ImGui::SameLine();
  ImGui::BeginDisabled(!s || !s->has_frame);
  if (ImGui::Button("Label by clicking...")) {
    t.labelling = true;
    t.label_left.clear();
    t.label_right.clear();
  }
  ImGui::EndDisabled();
  Tip("Freezes the frame; click each marker in layout order (the panel names the next one). Clicks snap to the "
      "nearest candidate within 10 px.");
  if (ImGui::TreeNode("Layout file")) {
    ImGui::SetNextItemWidth(-60);
    ImGui::InputTextWithHint("##layout", "assets/markers/default_12.json", &t.layout_path_field);
    ImGui::SameLine();
    if (ImGui::Button("Load")) {
      studio.session.UseTrackingLayout(t.layout_path_field);
    }
    ImGui::TreePop();
  }
}

void DrawNeutralSection(Studio& studio) {
  TrackStepState& t = studio.track;
  if (!ImGui::CollapsingHeader("Neutral and head frame", ImGuiTreeNodeFlags_DefaultOpen)) return;
  const TrackSnapshot* s = t.snapshot.get();
  if (s && s->neutral_ready) {
    ImGui::TextColored(kGood, "Neutral recorded");
    ImGui::SameLine();
    ImGui::TextDisabled("(%d frames)", s->neutral_needed);
  } else if (s) {
    const float f = s->neutral_needed ? static_cast<float>(s->neutral_collected) / s->neutral_needed : 0.f;
    char text[64];
    std::snprintf(text, sizeof(text), "neutral %d / %d frames", s->neutral_collected, s->neutral_needed);
    ImGui::ProgressBar(f, ImVec2(-1, 0), text);
  }
  const session::TrackingPart& tracking = studio.session.tracking();
  int neutral_frames = tracking.options.neutral_frames;
  ImGui::SetNextItemWidth(120);
  if (ImGui::SliderInt("Frames", &neutral_frames, 1, 120)) studio.session.SetNeutralFrames(neutral_frames);
  Tip("Frames averaged into the neutral reference (30 = 1 s at 30 Hz). Hold a neutral expression meanwhile.");
  ImGui::SameLine();
  ImGui::BeginDisabled(!tracking.worker || !s || !s->initialised);
  if (ImGui::Button("Capture neutral")) {
    t.camera_from_head_ref.reset();
    studio.session.CaptureNeutral(neutral_frames);
  }
  ImGui::EndDisabled();
  Tip("Records the marker positions at rest in the head frame; each frame's divergences are measured from them.");
  if (tracking.worker && s) {
    ImGui::TextDisabled("Head frame: %s", s->result.camera_from_head ? "rigid fit of the anchors" : "not known yet");
  }
}

void DrawFilterSection(Studio& studio) {
  if (!ImGui::CollapsingHeader("Temporal filter", ImGuiTreeNodeFlags_DefaultOpen)) return;
  FilterSettings filter = studio.session.tracking().options.filter;
  static constexpr EnumChoice<FilterKind> kFilters[] = {
      {FilterKind::kNone, "none"}, {FilterKind::kMean3, "mean of 3 (paper)"}, {FilterKind::kOneEuro, "One Euro"}};
  ImGui::SetNextItemWidth(150);
  bool changed = EnumCombo("Filter", &filter.kind, kFilters);
  Tip("Smooths each marker's 3D position. The paper averages the last 3 frames; One Euro (Casiez et al. 2012) "
      "cuts jitter at rest and lag in motion.");
  if (filter.kind == FilterKind::kMean3) {
    ImGui::SetNextItemWidth(150);
    changed |= ImGui::SliderInt("Window (frames)", &filter.mean_window, 1, 15);
  } else if (filter.kind == FilterKind::kOneEuro) {
    float min_cutoff = static_cast<float>(filter.min_cutoff_hz), beta = static_cast<float>(filter.beta);
    float dcut = static_cast<float>(filter.derivative_cutoff_hz);
    ImGui::SetNextItemWidth(150);
    if (ImGui::SliderFloat("Min cutoff (Hz)", &min_cutoff, 0.05f, 10.f, "%.2f", ImGuiSliderFlags_Logarithmic)) {
      filter.min_cutoff_hz = min_cutoff;
      changed = true;
    }
    Tip("Cutoff at rest: lower = less jitter when still, more lag.");
    ImGui::SetNextItemWidth(150);
    if (ImGui::SliderFloat("Beta (1/mm)", &beta, 0.f, 1.f, "%.3f", ImGuiSliderFlags_Logarithmic)) {
      filter.beta = beta;
      changed = true;
    }
    Tip("How fast the cutoff rises with speed (Hz per mm/s): higher = less lag in fast motion.");
    ImGui::SetNextItemWidth(150);
    if (ImGui::SliderFloat("Speed cutoff (Hz)", &dcut, 0.1f, 10.f, "%.2f", ImGuiSliderFlags_Logarithmic)) {
      filter.derivative_cutoff_hz = dcut;
      changed = true;
    }
    Tip("Cutoff of the speed estimate itself.");
  }
  if (changed) studio.session.SetTrackingFilter(filter);
}

ImVec4 StatusColour(MarkerStatus s) {
  return s == MarkerStatus::kTracked ? kGood : s == MarkerStatus::kCarried ? kCarriedText : kBad;
}

void DrawMarkerTable(Studio& studio) {
  TrackStepState& t = studio.track;
  const MarkerLayout& layout = studio.session.tracking().layout;
  if (!ImGui::CollapsingHeader("Markers", ImGuiTreeNodeFlags_DefaultOpen)) return;
  const TrackSnapshot* s = t.snapshot.get();
  if (!s || s->result.markers.empty()) {
    ImGui::TextDisabled("No tracked frame yet.");
    return;
  }
  const ImGuiTableFlags flags =
      ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV | ImGuiTableFlags_SizingFixedFit | ImGuiTableFlags_ScrollY;
  const float height = ImGui::GetTextLineHeightWithSpacing() * (std::min<size_t>(s->result.markers.size(), 12) + 1.3f);
  if (!ImGui::BeginTable("markers", 5, flags, ImVec2(0, height))) return;
  ImGui::TableSetupScrollFreeze(0, 1);
  ImGui::TableSetupColumn("Marker", ImGuiTableColumnFlags_WidthStretch);
  ImGui::TableSetupColumn("Status");
  ImGui::TableSetupColumn("Gap %");
  ImGui::TableSetupColumn("Frames");
  ImGui::TableSetupColumn("Reproj");
  ImGui::TableHeadersRow();
  for (size_t i = 0; i < s->result.markers.size(); ++i) {
    const TrackedMarker& m = s->result.markers[i];
    const MarkerStats st = i < s->stats.size() ? s->stats[i] : MarkerStats{};
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    const bool anchor = i < layout.markers.size() && layout.markers[i].anchor;
    char label[96];
    std::snprintf(label, sizeof(label), "%s%s##row%zu", layout.markers[i].name.c_str(), anchor ? " (A)" : "", i);
    if (ImGui::Selectable(label, t.selected == static_cast<int>(i), ImGuiSelectableFlags_SpanAllColumns))
      t.selected = static_cast<int>(i);
    if (ImGui::IsItemHovered()) {
      ImGui::BeginTooltip();
      ImGui::Text("%s%s", layout.markers[i].name.c_str(), anchor ? " - anchor (defines the head frame)" : "");
      ImGui::Text("tracked %lld, carried %lld, lost %lld frames", static_cast<long long>(st.tracked),
                  static_cast<long long>(st.carried), static_cast<long long>(st.lost));
      if (m.epipolar_distance_px >= 0) ImGui::Text("epipolar distance %.2f px", m.epipolar_distance_px);
      if (m.divergence_mm) ImGui::Text("divergence from neutral %.2f mm", m.divergence_mm->norm());
      ImGui::EndTooltip();
    }
    ImGui::TableNextColumn();
    ImGui::TextColored(StatusColour(m.status), "%s", MarkerStatusName(m.status));
    ImGui::TableNextColumn();
    const double gap = st.GapPercent();
    ImGui::TextColored(gap < 1 ? kGood : gap < 5 ? kWarn : kBad, "%5.1f", gap);
    ImGui::TableNextColumn();
    ImGui::Text("%lld", static_cast<long long>(st.frames()));
    ImGui::TableNextColumn();
    if (m.reprojection_error_px >= 0)
      ImGui::Text("%.2f", m.reprojection_error_px);
    else
      ImGui::TextDisabled("-");
  }
  ImGui::EndTable();
  ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
  ImGui::TextWrapped("Gap %%: carried + lost frames since the template was set. Reproj: RMS reprojection error, px.");
  ImGui::PopStyleColor();
}

void DrawPlots(Studio& studio) {
  TrackStepState& t = studio.track;
  const MarkerLayout& layout = studio.session.tracking().layout;
  if (!ImGui::CollapsingHeader("Trajectory and jitter", ImGuiTreeNodeFlags_DefaultOpen)) return;
  if (layout.markers.empty() || t.history.empty()) {
    ImGui::TextDisabled("No tracked frame yet.");
    return;
  }
  t.selected = std::clamp(t.selected, 0, layout.size() - 1);
  ImGui::SetNextItemWidth(140);
  if (ImGui::BeginCombo("##plotmarker", layout.markers[t.selected].name.c_str())) {
    for (int i = 0; i < layout.size(); ++i)
      if (ImGui::Selectable(layout.markers[i].name.c_str(), i == t.selected)) t.selected = i;
    ImGui::EndCombo();
  }
  ImGui::SameLine();
  ImGui::SetNextItemWidth(-1);
  EnumCombo("##plotq", &t.plot_quantity, kQuantities);
  const PlotSeries series = MakePlotSeries(t.history[t.selected], t.plot_quantity);
  if (series.x.empty()) {
    ImGui::TextDisabled("No 3D samples of this marker yet%s.",
                        t.plot_quantity != PlotQuantity::kCamera ? " (needs the neutral)" : "");
    return;
  }
  const char* axes[] = {"x", "y", "z"};
  const ImVec4 colours[] = {ImVec4(0.95f, 0.45f, 0.4f, 1), ImVec4(0.5f, 0.9f, 0.45f, 1), ImVec4(0.45f, 0.65f, 1.f, 1)};
  const std::vector<float>* data[] = {&series.x, &series.y, &series.z};
  for (int a = 0; a < 3; ++a) {
    const auto [lo, hi] = std::minmax_element(data[a]->begin(), data[a]->end());
    const float mid = 0.5f * (*lo + *hi), half = std::max(1.f, 0.5f * (*hi - *lo) * 1.15f);
    char overlay[64];
    std::snprintf(overlay, sizeof(overlay), "%s %.1f mm", axes[a], data[a]->back());
    ImGui::PushStyleColor(ImGuiCol_PlotLines, colours[a]);
    ImGui::PlotLines(("##p" + std::to_string(a)).c_str(), data[a]->data(), static_cast<int>(data[a]->size()), 0,
                     overlay, mid - half, mid + half, ImVec2(ImGui::GetContentRegionAvail().x, 40));
    ImGui::PopStyleColor();
  }
  Tip("The last frames of the chosen marker, mm. Head frame: +X subject's left, +Y up, +Z out of the face, origin "
      "at the anchors' centre; divergence: head-frame position minus the neutral.");
  char overlay[96];
  std::snprintf(overlay, sizeof(overlay), "jitter rms %.3f mm (last %d)", series.jitter_rms_mm, series.jitter_window);
  ImGui::PushStyleColor(ImGuiCol_PlotLines, ImVec4(1.f, 0.8f, 0.35f, 1));
  ImGui::PlotLines("##jitter", series.jitter.data(), static_cast<int>(series.jitter.size()), 0, overlay, 0.f,
                   std::max(0.2f, series.jitter_max_mm * 1.2f), ImVec2(ImGui::GetContentRegionAvail().x, 40));
  ImGui::PopStyleColor();
  Tip("Jitter: the frame-to-frame step |p(t) - p(t-1)| of the plotted position, mm; rms over the last second.");
}

void DrawDisplaySection(Studio& studio) {
  TrackStepState& t = studio.track;
  if (!ImGui::CollapsingHeader("Display")) return;
  ImGui::Checkbox("Candidates", &t.show_candidates);
  ImGui::SameLine();
  ImGui::Checkbox("Labels", &t.show_labels);
  ImGui::SameLine();
  ImGui::Checkbox("Epipolar", &t.show_epipolar);
  Tip("The epipolar line of the selected marker in the other view (where it must appear).");
  ImGui::SetNextItemWidth(-1);
  EnumCombo("##vpframe", &t.viewport_frame, kViewportFrames);
  Tip("The viewport shows the face mesh in its own frame. The 3D markers are placed on it by a rigid fit of the "
      "neutral anchors to the layout's canonical anchors: in the head frame the head's motion is removed; in the "
      "camera frame it is kept (relative to the pose when the neutral was recorded).");
  ImGui::Checkbox("Divergence vectors", &t.show_divergence);
}

}  // namespace

void TickTrackStep(Studio& studio) {
  TrackStepState& t = studio.track;
  FollowColour(studio);
  studio.session.FreezeTracking(t.labelling || t.freeze);
  studio.session.TrackFrame(studio.preview.frame, studio.preview.last_index, studio.preview.clock);
  studio.session.RequestTrackingMasks(studio.step == Step::kTrack && t.mask != TrackMaskMode::kOff);
  FollowTracker(studio);
  t.snapshot = studio.session.tracking().snapshot;
  if (t.snapshot) AppendHistory(studio);
}

void DrawTrackStep(Studio& studio) {
  DrawStatus(studio);
  DrawColourSection(studio);
  DrawTemplateSection(studio);
  DrawNeutralSection(studio);
  DrawFilterSection(studio);
  DrawMarkerTable(studio);
  DrawPlots(studio);
  DrawDisplaySection(studio);
  SetTrackStereoHooks(studio);
  SetTrackViewportHooks(studio);
}

}  // namespace facecap::app
