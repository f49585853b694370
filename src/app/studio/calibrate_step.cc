#include "app/studio/calibrate_step.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <filesystem>

#include "app/studio/studio_state.h"
#include "app/studio/widgets.h"
#include "facecap/calib/rig_file.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;
using namespace widgets;

constexpr EnumChoice<TargetChoice> kTargets[] = {{TargetChoice::kCircles30, "circles30 (the paper's 30 circles)"},
                                                 {TargetChoice::kChessboard, "chessboard:9x6:25"},
                                                 {TargetChoice::kAsymmetricCircles, "acircles:4x11:20"},
                                                 {TargetChoice::kCustom, "custom..."}};
constexpr EnumChoice<calib::CalibrationMethod> kMethods[] = {
    {calib::CalibrationMethod::kZhang, "Zhang (OpenCV)",
     "cv::calibrateCamera per camera (Zhang 2000), then cv::stereoCalibrate refining everything."},
    {calib::CalibrationMethod::kTsai, "Tsai 1987",
     "Tsai's model per camera over all views (the paper's method), converted to OpenCV's model, then refined "
     "jointly by cv::stereoCalibrate."}};
constexpr EnumChoice<PrintFormat> kPrintFormats[] = {{PrintFormat::kPng, "PNG"}, {PrintFormat::kSvg, "SVG (mm)"}};

// The spec of a usual target ("circles30", ...); empty for a custom one.
std::string TargetSpec(TargetChoice choice) {
  switch (choice) {
    case TargetChoice::kCircles30: return "circles30";
    case TargetChoice::kChessboard: return "chessboard:9x6:25";
    case TargetChoice::kAsymmetricCircles: return "acircles:4x11:20";
    case TargetChoice::kCustom: return "";
  }
  return "";
}

bool PageAvailable(const CalibrateStepState& s, WizardPage page) {
  switch (page) {
    case WizardPage::kResults:
    case WizardPage::kVerify:
    case WizardPage::kSave: return s.result != nullptr;
    default: return true;
  }
}

// The wizard's steps as a row of numbered tabs.
void DrawStepBar(CalibrateStepState& s) {
  const float width = ImGui::GetContentRegionAvail().x;
  const float tab_w = (width - 6 * 3.f) / 7.f;
  for (int i = 0; i < 7; ++i) {
    const WizardPage page = static_cast<WizardPage>(i);
    const bool current = s.page == page, available = PageAvailable(s, page);
    const bool done = static_cast<int>(s.page) > i;
    ImGui::PushStyleColor(ImGuiCol_Button, current ? ImVec4(0.26f, 0.46f, 0.72f, 1.f)
                                           : done  ? ImVec4(0.18f, 0.28f, 0.36f, 1.f)
                                                   : ImVec4(0.16f, 0.17f, 0.2f, 1.f));
    ImGui::PushStyleVar(ImGuiStyleVar_FramePadding, ImVec2(2, 3));
    ImGui::BeginDisabled(!available);
    char label[16];
    std::snprintf(label, sizeof(label), "%d##wiz%d", i + 1, i);
    if (ImGui::Button(label, ImVec2(tab_w, 0))) s.page = page;
    ImGui::EndDisabled();
    ImGui::PopStyleVar();
    ImGui::PopStyleColor();
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) ImGui::SetTooltip("%s", kWizardPageNames[i]);
    if (i < 6) ImGui::SameLine(0, 3.f);
  }
  ImGui::TextColored(kHeading, "Step %d of 7: %s", static_cast<int>(s.page) + 1,
                     kWizardPageNames[static_cast<int>(s.page)]);
}

void DrawNavigation(CalibrateStepState& s) {
  ImGui::Spacing();
  ImGui::Separator();
  const int i = static_cast<int>(s.page);
  ImGui::BeginDisabled(i == 0);
  if (ImGui::Button("< Back", ImVec2(90, 0))) s.page = static_cast<WizardPage>(i - 1);
  ImGui::EndDisabled();
  const bool can_next = i < 6 && PageAvailable(s, static_cast<WizardPage>(i + 1));
  ImGui::SameLine(ImGui::GetWindowContentRegionMax().x - 90);
  ImGui::BeginDisabled(!can_next);
  if (ImGui::Button("Next >", ImVec2(90, 0))) s.page = static_cast<WizardPage>(i + 1);
  ImGui::EndDisabled();
}

void DrawLiveStatus(Studio& studio) {
  const CalibrateStepState& s = studio.calibrate;
  if (!studio.session.capture()) {
    ImGui::TextColored(kWarn, "No source open.");
    ImGui::TextDisabled("Open cameras, a take, or the synthetic\ncalibration target in the Capture step.");
    return;
  }
  auto side = [&](const char* name, const calib::TargetDetection& d) {
    if (s.live.frame_index < 0)
      StatusDot(kMuted, std::string(name) + ": detecting...");
    else if (d.found)
      StatusDot(kGood, std::string(name) + ": " + std::to_string(d.image_points_px.size()) + " points");
    else
      StatusDot(kWarn, std::string(name) + ": " + (d.reason.empty() ? "not found" : d.reason));
  };
  ImGui::PushTextWrapPos(0.f);
  side("Left", s.live.left);
  side("Right", s.live.right);
  ImGui::PopTextWrapPos();
}

void DrawTargetPage(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  ImGui::TextWrapped("Choose the printed target and the calibration method.");
  ImGui::SetNextItemWidth(-1);
  if (EnumCombo("##target", &s.target_choice, kTargets) && s.target_choice != TargetChoice::kCustom)
    SetCalibrationTarget(studio, TargetSpec(s.target_choice));
  if (s.target_choice == TargetChoice::kCustom) {
    ImGui::SetNextItemWidth(-1);
    if (ImGui::InputTextWithHint("##spec", "chessboard:NXxNY:MM | acircles:NXxNY:MM", &s.target_spec,
                                 ImGuiInputTextFlags_EnterReturnsTrue))
      SetCalibrationTarget(studio, s.target_spec);
    ImGui::TextDisabled("Enter applies. NX x NY inner corners, square in mm.");
  }
  if (!s.target_error.empty()) {
    ImGui::PushTextWrapPos(0.f);
    ImGui::TextColored(kBad, "%s", s.target_error.c_str());
    ImGui::PopTextWrapPos();
  } else if (s.target) {
    const PlanarTarget& t = *s.target;
    LabelValue("Features",
               std::to_string(t.points_mm.size()) + (t.kind == TargetKind::kChessboard ? " corners" : " circles"));
    LabelValue("Pitch", Format("%.1f mm", t.pitch_mm));
    LabelValue("Sheet", Format("%.0f x %.0f mm", t.width_mm, t.height_mm));
  }
  Heading("Method");
  EnumRadios(&s.method, kMethods);
  Heading("Live detection");
  DrawLiveStatus(studio);
}

void DrawPrintPage(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  if (!s.target) {
    ImGui::TextColored(kWarn, "Choose a valid target first.");
    return;
  }
  ImGui::TextWrapped("Write the target at exact scale, print it at 100%% (actual size) and glue it to something flat.");
  EnumRadios(&s.print_format, kPrintFormats);
  if (s.print_format == PrintFormat::kPng) {
    ImGui::SameLine();
    ImGui::SetNextItemWidth(90);
    ImGui::InputInt("dpi", &s.print_dpi, 50, 100);
    s.print_dpi = std::clamp(s.print_dpi, 50, 1200);
  }
  const std::string ext = s.print_format == PrintFormat::kPng ? ".png" : ".svg";
  std::string base = s.target->spec;
  std::replace(base.begin(), base.end(), ':', '_');
  if (s.print_path.empty() || fs::path(s.print_path).extension() != ext)
    s.print_path = (fs::current_path() / ("target_" + base + ext)).string();
  ImGui::SetNextItemWidth(-1);
  ImGui::InputText("##printpath", &s.print_path);
  ImGui::BeginDisabled(s.print_job.running());
  if (ImGui::Button("Write printable target", ImVec2(-1, 0))) SubmitPrintTarget(studio);
  ImGui::EndDisabled();
  if (!s.printed_path.empty()) {
    ImGui::TextColored(kGood, "Written:");
    ImGui::PushTextWrapPos(0.f);
    ImGui::TextUnformatted(s.printed_path.c_str());
    ImGui::PopTextWrapPos();
    ImGui::TextDisabled("Check: one pitch should measure %.1f mm on paper.", s.target->pitch_mm);
  }
}

void DrawViewsPage(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  DrawLiveStatus(studio);
  const calib::ViewCollector* views = studio.session.calibration_views();
  const int kept = views ? static_cast<int>(views->views().size()) : 0;
  ImGui::Spacing();
  const bool can_capture =
      studio.session.capture() && s.target && !studio.preview.frame.left.empty() && !s.capture_job.running();
  ImGui::BeginDisabled(!can_capture);
  if (ImGui::Button("Capture view", ImVec2(130, 0))) SubmitCaptureView(studio, false);
  ImGui::EndDisabled();
  Tip("Detects the target at full precision in the current frame and keeps the view if it is fully seen, sharp and "
      "new.");
  ImGui::SameLine();
  ImGui::Checkbox("Automatic", &s.auto_capture);
  Help(
      "Takes a view by itself whenever the target is held steady, fully seen in both cameras, sharp, "
      "and in a pose different from every view already kept.");
  if (!s.last_verdict.empty()) {
    ImGui::PushTextWrapPos(0.f);
    ImGui::TextColored(s.last_accepted ? kGood : kWarn, "%s", s.last_verdict.c_str());
    ImGui::PopTextWrapPos();
  }
  Heading("Coverage");
  ImGui::SameLine();
  ImGui::TextDisabled("%d views, %.0f%% of cells", kept, views ? 100.0 * views->CoverageFraction() : 0.0);
  DrawCoverageMaps(views, ImGui::GetContentRegionAvail().x);
  ImGui::Checkbox("Show on the images", &s.show_coverage);
  ImGui::SameLine();
  ImGui::Checkbox("Point order", &s.show_ordering);
  ImGui::TextDisabled("Fill every cell: move the target to the corners,\ntilt it, and vary the distance.");
  if (kept > 0 && ImGui::TreeNodeEx("Kept views", ImGuiTreeNodeFlags_None, "Kept views (%d)", kept)) {
    for (int i = 0; i < kept; ++i) {
      ImGui::PushID(i);
      if (ImGui::SmallButton("x")) {
        studio.session.RemoveCalibrationView(i);
        ImGui::PopID();
        break;
      }
      Tip("Drop this view");
      ImGui::SameLine();
      ImGui::TextUnformatted(views->views()[i].name.c_str());
      ImGui::PopID();
    }
    ImGui::TreePop();
  }
  if (!s.rejected.empty()) {
    ImGui::TextColored(kWarn, "Rejected (%d)", static_cast<int>(s.rejected.size()));
    ImGui::PushTextWrapPos(0.f);
    for (size_t i = 0; i < std::min<size_t>(s.rejected.size(), 5); ++i)
      ImGui::TextDisabled("%s: %s", s.rejected[i].name.c_str(), s.rejected[i].reason.c_str());
    ImGui::PopTextWrapPos();
  }
  ImGui::Spacing();
  ImGui::BeginDisabled(kept < 3 || s.solve_job.running());
  if (ImGui::Button(kept < 3 ? "Solve (needs 3+ views)" : "Solve now", ImVec2(-1, 0))) {
    s.page = WizardPage::kSolve;
    SubmitSolve(studio);
  }
  ImGui::EndDisabled();
  if (kept > 0 && kept < 8) ImGui::TextDisabled("10 to 20 well spread views give a good rig.");
}

void DrawSolvePage(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  const calib::ViewCollector* views = studio.session.calibration_views();
  const int kept = views ? static_cast<int>(views->views().size()) : 0;
  LabelValue("Views", std::to_string(kept));
  LabelValue("Method", s.method == calib::CalibrationMethod::kTsai ? "Tsai 1987" : "Zhang (OpenCV)");
  LabelValue("Target", s.target ? s.target->spec : "-");
  ImGui::Spacing();
  if (s.solve_job.running()) {
    ImGui::ProgressBar(s.solve_job.progress(), ImVec2(-1, 0));
    ImGui::TextDisabled("%s", s.solve_job.stage().c_str());
    if (ImGui::Button("Cancel", ImVec2(90, 0))) s.solve_job.Cancel();
  } else {
    ImGui::BeginDisabled(kept < 3);
    if (ImGui::Button(s.result ? "Solve again" : "Solve", ImVec2(-1, 0))) SubmitSolve(studio);
    ImGui::EndDisabled();
    if (s.solve_job.finished() && !s.result) ImGui::TextColored(kBad, "The last solve failed: see the messages.");
    if (s.result) ImGui::TextColored(kGood, "Solved: see Results.");
  }
}

void ErrorRow(const char* label, double value, const char* unit, double good, double ok) {
  if (value < 0) {
    LabelValue(label, "-");
    return;
  }
  const ImVec4 colour = value <= good ? kGood : value <= ok ? kWarn : kBad;
  char text[64];
  std::snprintf(text, sizeof(text), "%.3f %s", value, unit);
  LabelValue(label, text, 150.f, &colour);
}

void DrawResultsPage(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  if (!s.result) return;
  const calib::StereoCalibrationResult& r = *s.result;
  const calib::RigErrors& e = r.rig.errors;
  ImGui::TextColored(kMuted, "%s, %d views used, %d rejected", r.rig.method.c_str(), e.views_used, e.views_rejected);
  ErrorRow("Reprojection left", e.left_rms_px, "px", 0.3, 0.8);
  ErrorRow("Reprojection right", e.right_rms_px, "px", 0.3, 0.8);
  ErrorRow("Stereo RMS", e.stereo_rms_px, "px", 0.3, 0.8);
  ErrorRow("Epipolar RMS", e.epipolar_rms_px, "px", 0.3, 0.8);
  if (e.target_error_mean_mm >= 0) {
    const ImVec4 c = e.target_error_mean_mm <= 0.5 ? kGood : e.target_error_mean_mm <= 1.0 ? kWarn : kBad;
    LabelValue("Target 3D error", Format("%.3f +- %.3f mm", e.target_error_mean_mm, e.target_error_std_mm), 150.f, &c);
    Tip("Each view's points triangulated and rigidly fitted to the known layout (the paper: ~1 mm +- 0.48 mm).");
  }
  const StereoRig& rig = r.rig.rig;
  LabelValue("Baseline", Format("%.2f mm", rig.BaselineMm()), 150.f);
  const std::optional<StereoRig>& truth = studio.session.source().truth_rig;
  if (truth) {
    ImGui::SameLine();
    ImGui::TextDisabled("(truth %.2f)", truth->BaselineMm());
  }
  if (ImGui::TreeNode("Intrinsics")) {
    const CameraIntrinsics* cams[2] = {&rig.left, &rig.right};
    for (int c = 0; c < 2; ++c) {
      ImGui::TextColored(kMuted, c == 0 ? "left" : "right");
      ImGui::Text("f %.2f / %.2f px  c (%.1f, %.1f)", cams[c]->fx_px, cams[c]->fy_px, cams[c]->cx_px, cams[c]->cy_px);
      ImGui::Text("k1 %.4f  k2 %.4f  p %.4f %.4f", cams[c]->dist[0], cams[c]->dist[1], cams[c]->dist[2],
                  cams[c]->dist[3]);
      if (truth) {
        const CameraIntrinsics& t = c == 0 ? truth->left : truth->right;
        ImGui::TextDisabled("truth f %.2f / %.2f  c (%.1f, %.1f)", t.fx_px, t.fy_px, t.cx_px, t.cy_px);
      }
    }
    ImGui::TreePop();
  }
  Heading("Per-view residuals");
  std::vector<float> rms, mm;
  float max_rms = 0.f, max_mm = 0.f;
  for (const calib::ViewReport& v : r.views) {
    if (!v.used) continue;
    rms.push_back(static_cast<float>(std::max(v.left_rms_px, v.right_rms_px)));
    mm.push_back(static_cast<float>(std::max(0.0, v.target_error_mean_mm)));
    max_rms = std::max(max_rms, rms.back());
    max_mm = std::max(max_mm, mm.back());
  }
  const float width = ImGui::GetContentRegionAvail().x;
  char overlay[64];
  std::snprintf(overlay, sizeof(overlay), "reprojection RMS, max %.3f px", max_rms);
  ImGui::PlotHistogram("##rms", rms.data(), static_cast<int>(rms.size()), 0, overlay, 0.f, max_rms * 1.25f + 1e-6f,
                       ImVec2(width, 64));
  Tip("Per used view: the worse of the left and right reprojection RMS. A bar far above the others is a bad view: drop "
      "it in Views and solve again.");
  std::snprintf(overlay, sizeof(overlay), "target 3D error, max %.3f mm", max_mm);
  ImGui::PushStyleColor(ImGuiCol_PlotHistogram, ImVec4(0.35f, 0.7f, 0.95f, 1.f));
  ImGui::PlotHistogram("##mm", mm.data(), static_cast<int>(mm.size()), 0, overlay, 0.f, max_mm * 1.25f + 1e-6f,
                       ImVec2(width, 64));
  ImGui::PopStyleColor();
  int unused = 0;
  for (const calib::ViewReport& v : r.views) unused += v.used ? 0 : 1;
  if (unused > 0) {
    ImGui::TextColored(kWarn, "Not used (%d)", unused);
    ImGui::PushTextWrapPos(0.f);
    for (const calib::ViewReport& v : r.views)
      if (!v.used) ImGui::TextDisabled("%s: %s", v.name.c_str(), v.reason.c_str());
    ImGui::PopTextWrapPos();
  }
  Heading("Preview");
  ImGui::Checkbox("Undistorted images", &s.undistort_preview);
  Tip("Shows both cameras through the solved distortion: straight edges should look straight.");
}

void DrawVerifyPage(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  ImGui::TextWrapped(
      "Hold the target at a new distance (not one of the calibration views). The rig "
      "triangulates it and measures the spacing of neighbouring points.");
  DrawLiveStatus(studio);
  ImGui::Checkbox("Measure continuously", &s.verify_continuous);
  ImGui::SameLine();
  ImGui::BeginDisabled(s.verify_job.running() || !studio.session.capture());
  if (ImGui::Button("Measure")) SubmitVerify(studio);
  ImGui::EndDisabled();
  if (s.verify) {
    const VerifyMeasurement& m = *s.verify;
    Heading("Measured");
    LabelValue("Distance", Format("%.0f mm", m.distance_mm), 150.f);
    const double error = m.pitch_mean_mm - m.pitch_nominal_mm;
    const ImVec4 c = std::abs(error) < 0.1 ? kGood : std::abs(error) < 0.5 ? kWarn : kBad;
    LabelValue("Pitch", Format("%.3f +- %.3f mm", m.pitch_mean_mm, m.pitch_std_mm), 150.f, &c);
    LabelValue("Nominal", Format("%.3f mm", m.pitch_nominal_mm), 150.f);
    LabelValue("Scale error", Format("%+.3f mm (%+.2f%%)", error, 100.0 * error / m.pitch_nominal_mm), 150.f, &c);
    LabelValue("Shape fit", Format("%.3f +- %.3f mm", m.fit_mean_mm, m.fit_std_mm), 150.f);
    Tip("All points rigidly fitted to the known layout: mean and std of the distances.");
    ImGui::TextDisabled("%d neighbour pairs, frame %lld", m.pairs, static_cast<long long>(m.frame_index));
  }
  if (!s.verify_message.empty()) ImGui::TextColored(kWarn, "%s", s.verify_message.c_str());
}

void DrawSavePage(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  if (s.rig_path.empty()) s.rig_path = (fs::current_path() / "rig.yml").string();
  ImGui::TextWrapped("Save the rig (YAML, readable by OpenCV: K1 D1 K2 D2 R T) and make it the studio's rig.");
  ImGui::SetNextItemWidth(-1);
  ImGui::InputText("##rigpath", &s.rig_path);
  ImGui::BeginDisabled(!s.result);
  if (ImGui::Button("Save rig and use it", ImVec2(-1, 0))) {
    try {
      calib::SaveRig(s.rig_path, s.result->rig);
      studio.session.UseRig(s.result->rig.rig, s.rig_path);
      studio.log.Info("rig saved to " + s.rig_path + " and in use");
    } catch (const std::exception& e) {
      studio.log.Error(e.what());
    }
  }
  ImGui::EndDisabled();
  Heading("Or load a rig");
  ImGui::SetNextItemWidth(-60);
  ImGui::InputTextWithHint("##loadrig", "rig.yml", &s.load_path);
  ImGui::SameLine();
  if (ImGui::Button("Load")) {
    try {
      const calib::RigFile rig = calib::LoadRig(s.load_path);
      studio.session.UseRig(rig.rig, s.load_path);
      studio.log.Info("rig " + s.load_path + " loaded: baseline " + Format("%.2f mm", rig.rig.BaselineMm()));
    } catch (const std::exception& e) {
      studio.log.Error(e.what());
    }
  }
}

}  // namespace

void DrawCalibrateStep(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  if (s.demo && s.page == WizardPage::kTarget) {
    s.page = WizardPage::kViews;
    s.auto_capture = true;
  }
  studio.stereo_hooks.overlay = [&studio](ImDrawList* draw, View view, const ImagePlacement& place) {
    DrawCalibrationOverlay(studio, draw, static_cast<int>(view), place);
  };
  if (studio.session.rig().rig)
    StatusDot(kGood, "Rig in use: " + fs::path(studio.session.rig().path).filename().string() +
                         Format(" (baseline %.1f mm)", studio.session.rig().rig->BaselineMm()));
  else
    StatusDot(kMuted, "No rig in use yet");
  ImGui::Spacing();
  DrawStepBar(s);
  ImGui::Spacing();
  switch (s.page) {
    case WizardPage::kTarget: DrawTargetPage(studio); break;
    case WizardPage::kPrint: DrawPrintPage(studio); break;
    case WizardPage::kViews: DrawViewsPage(studio); break;
    case WizardPage::kSolve: DrawSolvePage(studio); break;
    case WizardPage::kResults: DrawResultsPage(studio); break;
    case WizardPage::kVerify: DrawVerifyPage(studio); break;
    case WizardPage::kSave: DrawSavePage(studio); break;
  }
  DrawNavigation(s);
}

}  // namespace facecap::app
