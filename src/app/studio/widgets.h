// The studio's widget kit, used by every step: status colours, section headings, help markers and
// tooltips, combos and radio rows over real enums, disabled scopes, plots with a cursor, and
// sizes and durations as text. Steps draw with these, not with their own variants.
#pragma once

#include <imgui.h>

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace facecap::app::widgets {

inline const ImVec4 kHeading(0.55f, 0.78f, 1.f, 1.f);
inline const ImVec4 kGood(0.35f, 0.85f, 0.45f, 1.f);
inline const ImVec4 kWarn(1.f, 0.78f, 0.3f, 1.f);
inline const ImVec4 kBad(1.f, 0.42f, 0.38f, 1.f);
inline const ImVec4 kMuted(0.6f, 0.63f, 0.68f, 1.f);

inline ImVec4 ToImVec(const Eigen::Vector4f& c) { return ImVec4(c[0], c[1], c[2], c[3]); }

// A section heading: a separator, then the title in the heading colour.
inline void Heading(const char* title) {
  ImGui::Spacing();
  ImGui::Separator();
  ImGui::TextColored(kHeading, "%s", title);
}
// The first heading of a panel (no separator above it).
inline void Title(const char* title) { ImGui::TextColored(kHeading, "%s", title); }

// A "(?)" marker with a tooltip, on the same line as the previous item.
// Tooltip on the last item (also while it is disabled), wrapped at a readable width.
inline void Tip(const char* text) {
  if (!ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) return;
  ImGui::BeginTooltip();
  ImGui::PushTextWrapPos(ImGui::GetFontSize() * 28.f);
  ImGui::TextUnformatted(text);
  ImGui::PopTextWrapPos();
  ImGui::EndTooltip();
}
inline void Tip(const std::string& text) { Tip(text.c_str()); }

// A "(?)" marker with a tooltip, on the same line as the previous item.
inline void Help(const char* text) {
  ImGui::SameLine();
  ImGui::TextDisabled("(?)");
  Tip(text);
}

// Items drawn while this lives are disabled when `disabled` (ImGui::BeginDisabled, always paired).
class Disabled {
 public:
  explicit Disabled(bool disabled) { ImGui::BeginDisabled(disabled); }
  ~Disabled() { ImGui::EndDisabled(); }
  Disabled(const Disabled&) = delete;
  Disabled& operator=(const Disabled&) = delete;
};

// One choice of an enum for a combo or a row of radio buttons, with an optional tooltip.
template <typename T>
struct EnumChoice {
  T value;
  const char* label;
  const char* tip = nullptr;
};

// A combo over the choices of an enum; returns true when the user picked another one.
template <typename T, size_t N>
bool EnumCombo(const char* label, T* value, const EnumChoice<T> (&choices)[N]) {
  const char* preview = "";
  for (const auto& c : choices)
    if (c.value == *value) preview = c.label;
  bool changed = false;
  if (ImGui::BeginCombo(label, preview)) {
    for (const auto& c : choices) {
      const bool selected = c.value == *value;
      if (ImGui::Selectable(c.label, selected) && !selected) {
        *value = c.value;
        changed = true;
      }
      if (c.tip) Tip(c.tip);
      if (selected) ImGui::SetItemDefaultFocus();
    }
    ImGui::EndCombo();
  }
  return changed;
}

// The choices as radio buttons on one line; returns true when the user picked another one.
template <typename T, size_t N>
bool EnumRadios(T* value, const EnumChoice<T> (&choices)[N]) {
  bool changed = false;
  for (size_t i = 0; i < N; ++i) {
    if (i > 0) ImGui::SameLine();
    if (ImGui::RadioButton(choices[i].label, *value == choices[i].value) && *value != choices[i].value) {
      *value = choices[i].value;
      changed = true;
    }
    if (choices[i].tip) Tip(choices[i].tip);
  }
  return changed;
}

// A line plot of `values` across the available width with a vertical cursor at `cursor` (0..1 of
// the width; negative: none), `overlay` written over it.
inline void PlotWithCursor(const char* id, const std::vector<float>& values, const char* overlay, float lo, float hi,
                           float height, float cursor) {
  ImGui::PlotLines(id, values.data(), static_cast<int>(values.size()), 0, overlay, lo, hi,
                   ImVec2(ImGui::GetContentRegionAvail().x, height));
  if (cursor < 0.f) return;
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  const float x = a.x + (b.x - a.x) * cursor;
  ImGui::GetWindowDrawList()->AddLine(ImVec2(x, a.y), ImVec2(x, b.y), IM_COL32(255, 215, 60, 200), 1.5f);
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
  if (colour)
    ImGui::TextColored(*colour, "%s", value.c_str());
  else
    ImGui::TextUnformatted(value.c_str());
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
