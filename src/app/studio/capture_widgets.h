// Small ImGui helpers shared by the Capture and Calibrate panels: section headings, tooltips,
// status colours, sizes and durations as text.
#pragma once

#include <imgui.h>

#include <cstdint>
#include <cstdio>
#include <string>

namespace facecap::app::widgets {

inline const ImVec4 kHeading(0.55f, 0.78f, 1.f, 1.f);
inline const ImVec4 kGood(0.35f, 0.85f, 0.45f, 1.f);
inline const ImVec4 kWarn(1.f, 0.78f, 0.3f, 1.f);
inline const ImVec4 kBad(1.f, 0.42f, 0.38f, 1.f);
inline const ImVec4 kMuted(0.6f, 0.63f, 0.68f, 1.f);

// A section heading: a separator, then the title in the heading colour.
inline void Heading(const char* title) {
  ImGui::Spacing();
  ImGui::Separator();
  ImGui::TextColored(kHeading, "%s", title);
}

// A "(?)" marker with a tooltip, on the same line as the previous item.
inline void Help(const char* text) {
  ImGui::SameLine();
  ImGui::TextDisabled("(?)");
  if (ImGui::IsItemHovered()) {
    ImGui::BeginTooltip();
    ImGui::PushTextWrapPos(ImGui::GetFontSize() * 28.f);
    ImGui::TextUnformatted(text);
    ImGui::PopTextWrapPos();
    ImGui::EndTooltip();
  }
}

// Tooltip on the last item.
inline void Tip(const char* text) {
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", text);
}

// A filled dot in `colour` followed by text, e.g. the source state.
inline void StatusDot(const ImVec4& colour, const std::string& text) {
  const ImVec2 p = ImGui::GetCursorScreenPos();
  const float h = ImGui::GetTextLineHeight();
  ImGui::GetWindowDrawList()->AddCircleFilled(ImVec2(p.x + h * 0.5f, p.y + h * 0.5f), h * 0.32f,
                                              ImGui::ColorConvertFloat4ToU32(colour));
  ImGui::Dummy(ImVec2(h, h));
  ImGui::SameLine();
  ImGui::TextUnformatted(text.c_str());
}

// A label in the muted colour and a value after it, aligned at `value_x` in the window.
inline void LabelValue(const char* label, const std::string& value, float value_x = 130.f,
                       const ImVec4* colour = nullptr) {
  ImGui::TextColored(kMuted, "%s", label);
  ImGui::SameLine(value_x);
  if (colour) ImGui::TextColored(*colour, "%s", value.c_str());
  else ImGui::TextUnformatted(value.c_str());
}

inline std::string Format(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, a);
  return buf;
}
inline std::string Format(const char* fmt, double a, double b) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), fmt, a, b);
  return buf;
}

inline std::string Bytes(int64_t bytes) {
  if (bytes < 1024 * 1024) return Format("%.1f kB", bytes / 1024.0);
  if (bytes < int64_t{1024} * 1024 * 1024) return Format("%.1f MB", bytes / (1024.0 * 1024.0));
  return Format("%.2f GB", bytes / (1024.0 * 1024.0 * 1024.0));
}

inline std::string Duration(double seconds) {
  const int s = static_cast<int>(seconds);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%02d:%02d.%d", s / 60, s % 60, static_cast<int>((seconds - s) * 10));
  return buf;
}

}  // namespace facecap::app::widgets
