// A marker layout (assets/markers/*.json): names, which markers are anchors, and rough positions
// on a canonical face in the mesh frame (+X subject's left, +Y up, +Z out of the face, mm).
// Format: {"name": "default-12", "markers": [{"name": "forehead", "anchor": true,
//          "colour": "blue", "position_mm": [x, y, z]}, ...]}
#pragma once

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

namespace facecap {

struct LayoutMarker {
  std::string name;
  bool anchor = false;
  std::string colour = "blue";
  Eigen::Vector3d position_mm{0, 0, 0};  // canonical face, mesh frame
};

// What Validate accepts of a face layout (mm): every marker within this of the layout's centre,
// and no two stickers' centres closer than this.
inline constexpr double kMaxLayoutRadiusMm = 500;
inline constexpr double kMinMarkerSpacingMm = 2;

struct MarkerLayout {
  std::string name;
  std::vector<LayoutMarker> markers;

  int size() const { return static_cast<int>(markers.size()); }
  std::vector<int> AnchorIndices() const;
  std::optional<int> IndexOf(const std::string& marker_name) const;
  std::vector<std::string> Names() const;
  // For each name, whether the layout has it as an anchor (names it lacks: false).
  std::vector<bool> AnchorFlags(const std::vector<std::string>& marker_names) const;
  // Throws facecap::Error (prefixed by `source`) for duplicate or empty names, fewer than 3
  // markers, a marker farther than kMaxLayoutRadiusMm from the centre, two markers closer than
  // kMinMarkerSpacingMm, fewer than 3 anchors, or anchors that are (nearly) collinear.
  void Validate(const std::string& source) const;
};

// Parses and validates a layout; errors name `source` and the offending marker.
MarkerLayout MarkerLayoutFromJson(const nlohmann::json& json, const std::string& source);
nlohmann::json MarkerLayoutToJson(const MarkerLayout& layout);
MarkerLayout LoadTrackingLayout(const std::string& path);
// assets/markers/default_12.json: the paper's 12 markers, 4 anchors.
MarkerLayout LoadDefaultTrackingLayout();

}  // namespace facecap
